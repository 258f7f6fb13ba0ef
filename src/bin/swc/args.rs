//! The command line's grammar (clap): the subcommands, their arguments and help texts.

use clap::{Parser, Subcommand, ValueEnum};
use std::path::PathBuf;
use swc::driver;

#[derive(Parser)]
#[command(
    name = "swc",
    version,
    about = "Compile switched-system specs into correct-by-construction controllers"
)]
pub struct Cli {
    /// When to colour diagnostics.
    #[arg(long, value_enum, default_value_t = Colour::Auto, global = true)]
    pub color: Colour,
    /// Worker threads for the parallel stages (default: one per core, or RAYON_NUM_THREADS).
    /// Every output is bit-identical for any count.
    #[arg(long, global = true, value_parser = clap::value_parser!(u16).range(1..=1024))]
    pub threads: Option<u16>,
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Clone, Copy, ValueEnum)]
pub enum Colour {
    Auto,
    Always,
    Never,
}

#[derive(Subcommand)]
pub enum Command {
    /// Check the theorem conditions, derive η/ε and report what will be built.
    Check {
        /// The spec file (`.sw`, docs/language.md).
        spec: PathBuf,
        /// Print the report as JSON (docs/check-json.md).
        #[arg(long)]
        json: bool,
        /// Print only the certificate, as a spec snippet (for `lyapunov … auto`: what was found).
        #[arg(long)]
        print_certificate: bool,
        /// Report for this abstraction (as `swc synth --abstraction`): its estimate, and whether
        /// it applies.
        #[arg(long, value_enum, default_value_t = GraphArg::Auto)]
        abstraction: GraphArg,
        /// The memory budget `auto` chooses under (as `swc synth --max-memory`); a spec whose
        /// abstraction and controller would not fit in it is refused, as synth refuses it.
        #[arg(long, value_parser = driver::parse_bytes)]
        max_memory: Option<u128>,
        /// Report the split of `mpirun -n K swc synth` (docs/cluster.md): the slabs, the halo
        /// and the memory of each rank (`--max-memory` is then per rank).
        #[arg(long, value_name = "K", value_parser = clap::value_parser!(u32).range(1..=1_000_000))]
        ranks: Option<u32>,
    },
    /// Build the abstraction, solve the game and write the controller.
    Synth {
        /// The spec file (`.sw`, docs/language.md).
        spec: PathBuf,
        /// Output files (repeat `-o` for several); the format follows each extension: bin, json,
        /// csv, c (writes .c and .h), scots, dot, png, svg; decision trees: tree.json, tree.dot,
        /// tree.c (ctrl.tree.c and ctrl.tree.h: the C controller with the trees, not the table).
        #[arg(short, long, required = true)]
        output: Vec<PathBuf>,
        /// The format of every output, whatever its extension.
        #[arg(long)]
        format: Option<String>,
        /// Print the summary as JSON (the keys of `check --json` plus synthesis counts).
        #[arg(long)]
        json: bool,
        /// Who resolves the abstraction's nondeterminism (overrides the spec's `semantics`).
        #[arg(long, value_enum)]
        semantics: Option<SemanticsArg>,
        /// Refuse to build when the estimated memory exceeds this (e.g. 800M, 4G; default: half the RAM).
        #[arg(long, value_parser = driver::parse_bytes)]
        max_memory: Option<u128>,
        /// What a leaf of the decision trees holds (ctrl.tree.json, .tree.dot, .tree.c).
        #[arg(long, value_enum, default_value_t = LeavesArg::One)]
        tree_leaves: LeavesArg,
        /// The abstraction: computed on demand (implicit: affine modes, at most 8, a dwell time
        /// under 255 periods), stored tables, or chosen by the system (auto). Same controller
        /// either way.
        #[arg(long, value_enum, default_value_t = GraphArg::Auto)]
        abstraction: GraphArg,
        /// Reuse the stored abstraction saved in this file when it was built from the same
        /// dynamics and lattice (only sets, objective, semantics or dwell changed; checked before
        /// use); otherwise build it and save it there for the next run.
        #[arg(long, value_name = "FILE")]
        abstraction_cache: Option<PathBuf>,
    },
    /// Run the closed loop on the real dynamics with the tracking refinement, checking every
    /// guarantee at every sampling instant.
    Simulate {
        /// The spec file (`.sw`, docs/language.md).
        spec: PathBuf,
        /// The controller file `swc synth` wrote (ctrl.bin, or a tree.json).
        controller: PathBuf,
        /// Initial state, comma-separated (e.g. `--from 1.5,5.75`).
        #[arg(
            long,
            value_delimiter = ',',
            allow_hyphen_values = true,
            required = true
        )]
        from: Vec<f64>,
        /// Initial mode (by name); default: the first whose initial state is winning.
        #[arg(long)]
        mode: Option<String>,
        /// Number of sampling periods.
        #[arg(long, default_value_t = 1000)]
        steps: usize,
        /// Which allowed mode to apply.
        #[arg(long, value_enum, default_value_t = PolicyArg::Lazy)]
        policy: PolicyArg,
        /// Write the trajectory as CSV.
        #[arg(short, long)]
        output: Option<PathBuf>,
        /// Dense output: points per period in the CSV (exact flow between samples; 1 = samples only).
        #[arg(long, default_value_t = 1)]
        dense: usize,
        /// The disturbance on the plant, in the modes the spec gives a `disturbance` box:
        /// piecewise constant over 16 pieces a period, drawn from the box (random), the box's
        /// vertex that pushes the plant away from the symbolic state (worst), or none (zero).
        /// Default: random when the spec has a disturbance.
        #[arg(long, value_enum)]
        disturbance: Option<DisturbanceArg>,
        /// Measurement noise: the controller sees x plus noise drawn from the spec's
        /// `measurement error` box at every sample (random), or x itself (zero). Default:
        /// random when the spec has a measurement error.
        #[arg(long, value_enum)]
        noise: Option<NoiseArg>,
        /// The seed of the disturbance's and the noise's random numbers.
        #[arg(long, default_value_t = 0)]
        seed: u64,
    },
    /// Draw a controller map (PNG or SVG by extension), optionally with a trajectory.
    Plot {
        /// The controller file `swc synth` wrote (ctrl.bin, or a tree.json).
        controller: PathBuf,
        /// The picture to write: PNG or SVG, by its extension.
        #[arg(short, long)]
        output: PathBuf,
        /// A trajectory written by `swc simulate -o traj.csv`.
        #[arg(long)]
        trajectory: Option<PathBuf>,
        /// The controller's spec: its safe, avoid and target boxes are outlined.
        #[arg(long)]
        spec: Option<PathBuf>,
        /// The two state variables to draw (x, then y), e.g. `--axes t1,t2` (default: the first two).
        #[arg(long, value_delimiter = ',')]
        axes: Vec<String>,
        /// Where the slice cuts the other state variables, e.g. `--at t3=21` (default: the middle
        /// of the domain; the nearest lattice point is taken).
        #[arg(long, value_delimiter = ',')]
        at: Vec<String>,
    },
    /// Check a controller file against its spec, independently of the synthesis code.
    Verify {
        /// The spec file (`.sw`, docs/language.md).
        spec: PathBuf,
        /// The controller file `swc synth` wrote (ctrl.bin, or a tree.json).
        controller: PathBuf,
    },
    /// Print the header and counts of a controller file.
    Info {
        /// The controller file `swc synth` wrote (ctrl.bin, or a tree.json).
        controller: PathBuf,
    },
    /// Print a stage's output, for debugging swc itself.
    Debug {
        /// The stage whose output to print.
        #[arg(value_enum)]
        stage: Stage,
        /// The spec file (`.sw`, docs/language.md).
        spec: PathBuf,
    },
}

impl Command {
    /// The subcommand's name, for messages.
    pub fn name(&self) -> &'static str {
        match self {
            Command::Check { .. } => "check",
            Command::Synth { .. } => "synth",
            Command::Simulate { .. } => "simulate",
            Command::Plot { .. } => "plot",
            Command::Verify { .. } => "verify",
            Command::Info { .. } => "info",
            Command::Debug { .. } => "debug",
        }
    }
}

#[derive(Clone, Copy, ValueEnum)]
pub enum PolicyArg {
    /// Keep the current mode whenever it is allowed.
    Lazy,
    /// The allowed mode with the smallest index.
    First,
}

#[derive(Clone, Copy, ValueEnum)]
pub enum DisturbanceArg {
    /// Drawn uniformly from the box on every piece of a period.
    Random,
    /// Bang-bang: the vertex that pushes the plant away from the symbolic state.
    Worst,
    /// None: the nominal plant.
    Zero,
}

#[derive(Clone, Copy, ValueEnum)]
pub enum NoiseArg {
    /// Drawn uniformly from the measurement error's box at every sample.
    Random,
    /// None: the controller sees the plant's state.
    Zero,
}

#[derive(Clone, Copy, ValueEnum)]
pub enum GraphArg {
    /// The implicit abstraction where it applies, else the stored tables.
    Auto,
    /// Successor and predecessor tables in memory.
    Stored,
    /// Computed on demand: memory per lattice point, not per transition.
    Implicit,
}

impl GraphArg {
    pub fn graph(self) -> driver::Graph {
        match self {
            GraphArg::Auto => driver::Graph::Auto,
            GraphArg::Stored => driver::Graph::Stored,
            GraphArg::Implicit => driver::Graph::Implicit,
        }
    }
}

#[derive(Clone, Copy, ValueEnum)]
pub enum LeavesArg {
    /// One mode per leaf (determinized: the allowed mode of smallest index).
    One,
    /// Every mode allowed throughout the leaf (the lazy policy keeps the current one there).
    Sets,
    /// Sets that keep the current mode wherever the table allows it: the tree also tests the
    /// current mode, and the closed loop switches exactly where the table's does.
    Keep,
}

#[derive(Clone, Copy, ValueEnum)]
pub enum SemanticsArg {
    Adversarial,
    Choice,
}

#[derive(Clone, Copy, ValueEnum)]
pub enum Stage {
    Ast,
    Model,
    Certified,
}

/// The arguments of `swc simulate` after the spec.
pub struct SimulateArgs {
    pub controller: std::path::PathBuf,
    pub from: Vec<f64>,
    pub mode: Option<String>,
    pub steps: usize,
    pub policy: PolicyArg,
    pub output: Option<std::path::PathBuf>,
    pub dense: usize,
    pub disturbance: Option<DisturbanceArg>,
    pub noise: Option<NoiseArg>,
    pub seed: u64,
}
