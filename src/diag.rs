//! Diagnostics: the [`Span`] every stage carries, the [`Error`] type every stage returns, and
//! their rendering with miette.
//!
//! Error variants hold facts (spans, numbers, names); *all wording lives here*, in
//! [`Error::describe`], so messages stay consistent and every code is listed in one place
//! (`docs/errors.md` documents them). Nothing outside this module formats a user-facing error.

use std::fmt;

/// A byte range in the spec source. Small and `Copy`, so every value can remember where it came
/// from.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct Span {
    pub start: u32,
    pub end: u32,
}

impl Span {
    pub fn new(start: usize, end: usize) -> Span {
        Span {
            start: start as u32,
            end: end as u32,
        }
    }

    /// The smallest span covering both.
    pub fn to(self, other: Span) -> Span {
        Span {
            start: self.start.min(other.start),
            end: self.end.max(other.end),
        }
    }

    /// Clamped into `src` and moved onto character boundaries, so rendering never slices
    /// inside a UTF-8 sequence.
    fn source_span(self, src: &str) -> miette::SourceSpan {
        let fix = |mut i: usize| {
            i = i.min(src.len());
            while !src.is_char_boundary(i) {
                i -= 1;
            }
            i
        };
        let start = fix(self.start as usize);
        let end = fix(self.end as usize).max(start);
        (start, end - start).into()
    }
}

/// Something the user must change. Each variant is one stable diagnostic code.
#[derive(Clone, Debug, PartialEq)]
pub enum Error {
    // ---- syntax -------------------------------------------------------------------
    /// The file is not UTF-8 text.
    NotUtf8 { at: Span },
    /// The parser stopped: `expected` lists what would have been accepted at `at`.
    Syntax {
        at: Span,
        expected: Vec<String>,
        found: String,
        /// A help for a mistake recognised at `at` (`**` for `^`), instead of the general one.
        hint: Option<&'static str>,
    },
    /// Brackets nested deeper than the parser allows.
    TooDeep { at: Span, limit: usize },
    /// A system, state variable or mode name longer than the limit.
    NameTooLong {
        at: Span,
        bytes: usize,
        limit: usize,
    },
    /// An expression tree deeper than the limit without deep brackets: a long operator chain.
    /// `calls`: the function calls on its deepest path (nested calls, not a chain, when many).
    TooLongChain {
        at: Span,
        limit: usize,
        calls: usize,
    },

    // ---- names and values -------------------------------------------------------------
    /// A name that is neither a constant, a state variable nor a built-in.
    UnknownName {
        at: Span,
        name: String,
        suggestion: Option<String>,
    },
    /// `der x = …` for a name that is not a state variable.
    NotAState { at: Span, name: String },
    /// A mode referred to by a name that no `mode` declares.
    UnknownMode { at: Span, name: String },
    /// A name (constant, state, mode) or a statement given twice.
    Duplicate {
        at: Span,
        first: Span,
        what: &'static str,
        name: String,
    },
    /// A function that does not exist.
    UnknownFunction { at: Span, name: String },
    /// A function called with the wrong number of arguments.
    Arity {
        at: Span,
        name: String,
        expected: &'static str,
        found: usize,
    },
    /// An expression whose value is NaN or infinite.
    NonFinite { at: Span, value: f64 },
    /// A state variable where only constants may appear (matrices, boxes, parameters).
    NotConstant { at: Span, name: String },
    /// A parameter that must be positive and is not.
    NotPositive {
        at: Span,
        what: &'static str,
        value: f64,
    },
    /// A disturbance or a measurement error that leaves no room for any η > 0 at this ε.
    RobustInfeasible {
        at: Span,
        epsilon_at: Span,
        /// "disturbance" or "measurement error".
        what: &'static str,
        /// Its term (d/γ or ‖z‖) and the room f_i·ε − e it must stay below.
        term: f64,
        room: f64,
        epsilon: f64,
        /// Whether room/term is the exact largest multiple (affine modes) or an estimate.
        exact: bool,
    },
    /// `guarantee plant`: a box that the margin ε + δ leaves empty, or no δ.
    PlantMargin {
        at: Span,
        what: &'static str,
        margin: f64,
    },
    /// A bound that must be zero or more (a measurement error).
    NegativeBound {
        at: Span,
        what: &'static str,
        value: f64,
    },

    // ---- shapes -------------------------------------------------------------------------
    /// A matrix, vector or box whose size does not fit the state dimension.
    DimensionMismatch {
        at: Span,
        what: String,
        expected: String,
        found: String,
    },
    /// A matrix whose rows have different lengths.
    RaggedMatrix {
        at: Span,
        row: usize,
        expected: usize,
        found: usize,
    },
    /// A mode with no `der` equation for some state variable.
    MissingEquation {
        at: Span,
        mode: String,
        state: String,
    },
    /// A mode given both as equations and as matrices, or `b` without `A`.
    MixedDynamics { at: Span, mode: String },
    /// More modes than swc supports (255).
    TooManyModes { at: Span, count: usize },
    /// A mode with no dynamics at all.
    EmptyMode { at: Span, mode: String },
    /// A required statement is missing.
    Missing {
        at: Span,
        what: &'static str,
        example: &'static str,
    },

    // ---- certificates -----------------------------------------------------------------
    /// `lyapunov common` with per-mode matrices, or `multiple` without them.
    CertificateShape {
        at: Span,
        common: bool,
        modes: usize,
    },
    /// `multiple` certificates with no matrix for some mode.
    MissingModeCertificate { at: Span, mode: String },
    /// `auto` certificates need the SDP search, which this build does not have.
    AutoUnavailable { at: Span },
    /// The SDP found no common certificate for any κ > 0.
    NoCommonCertificate {
        at: Span,
        modes: Vec<String>,
        /// The smallest dwell time multiple certificates would need, if they exist.
        smallest_dwell: Option<f64>,
    },
    /// The SDP found no multiple certificates (μ² ≤ 10⁴) for any κ > 0.
    NoCertificate { at: Span },
    /// The SDP solver failed (not infeasibility).
    SolverFailed { at: Span, detail: String },
    /// M is not symmetric: entries (i, j) and (j, i) differ.
    NotSymmetric {
        at: Span,
        other: Span,
        i: usize,
        j: usize,
        mij: f64,
        mji: f64,
    },
    /// M is not positive definite, or (`resolution`: the accuracy of its eigenvalues in f64,
    /// above |λmin|) could not be proven so: too ill-conditioned to tell.
    NotPositiveDefinite {
        at: Span,
        lambda_min: f64,
        resolution: Option<f64>,
    },
    /// M has an entry so large (or so small) that its eigenvalues and the products xᵀMx
    /// overflow or underflow in f64: a scale, not a property of V, so it is refused by name.
    CertificateOutOfRange { at: Span, largest: f64 },
    /// An affine mode with an entry of A or b past 10¹⁵⁰: the conditions' products overflow.
    ModeOutOfRange {
        at: Span,
        mode: String,
        largest: f64,
    },
    /// A mode for which V does not decrease: κ_p ≤ 0 (eq. 2.2 fails).
    NotDecreasing {
        at: Span,
        certificate: Span,
        mode: String,
        kappa: f64,
    },
    /// A claimed κ larger than the true decay rate of some mode.
    KappaOverclaimed {
        at: Span,
        mode: String,
        claimed: f64,
        actual: f64,
    },
    /// A nonlinear mode's right-hand side may be undefined (or not differentiable) somewhere
    /// in the region R the plant can visit.
    UndefinedInRegion {
        at: Span,
        mode: String,
        what: &'static str,
        region: Vec<(f64, f64)>,
        /// The start box (part of the domain ⊕ ε) whose reach tube gets to `region`, where the
        /// tubes found it.
        from: Option<Vec<(f64, f64)>>,
    },
    /// A nonlinear mode does not contract in the certificate's metric at a point of R.
    NotContractingRegion {
        at: Span,
        certificate: Span,
        mode: String,
        region_box: Vec<(f64, f64)>,
        point: Vec<f64>,
        margin: f64,
        /// The largest real part of J's eigenvalues at the point where it is ≥ 0 (float): no
        /// metric contracts there.
        unstable: Option<f64>,
        /// Whether the point lies in the domain (else the plant reaches it within a period).
        in_domain: bool,
        /// What would help, where it is known (boxed: the variant stays small).
        hint: Box<ContractionHint>,
    },
    /// The contraction proof on R did not finish within its box budget.
    RegionBudget {
        at: Span,
        mode: String,
        evaluated: usize,
        region_box: Vec<(f64, f64)>,
        point: Vec<f64>,
        margin: f64,
        region: Vec<(f64, f64)>,
    },
    /// `lyapunov … auto`: a nonlinear mode's Jacobian at a point of R has an eigenvalue with
    /// real part ≥ 0 (float), so no metric contracts there.
    NoContractingMetric {
        at: Span,
        certificate: Span,
        mode: String,
        point: Vec<f64>,
        abscissa: f64,
        in_domain: bool,
    },
    /// The flow error of a nonlinear mode could not be proven small enough.
    FlowErrorUnproven {
        at: Span,
        mode: String,
        what: Option<&'static str>,
        bound: f64,
        eta: f64,
    },

    // ---- time ---------------------------------------------------------------------------
    /// τd is not an integer multiple of τs.
    DwellNotMultiple { at: Span, tau_d: f64, tau_s: f64 },
    /// N = τd/τs beyond the largest dwell count (2³² − 1).
    DwellTooLong { at: Span, steps: f64 },
    /// η = f·ε − e ≤ 0 for the given ε.
    EtaNotPositive {
        at: Span,
        factor_epsilon: f64,
        flow_error: f64,
        /// The largest |coordinate| of the domain, and its widest side: e grows with the
        /// coordinates' magnitude (rounding), which a domain far from 0 makes large.
        offset: f64,
        width: f64,
    },
    /// ‖[A b]‖·τs so large that the flow over one period cannot be computed (or is meaningless
    /// in floating point).
    FlowOutOfRange {
        at: Span,
        sampling: Span,
        mode: String,
        norm: f64,
    },
    /// No box around the domain holds every trajectory of one sampling period (the excursion
    /// bound of a nonlinear mode does not close).
    RegionUnbounded {
        at: Span,
        sampling: Span,
        mode: String,
        /// A sampling period for which the reach tubes of every nonlinear mode close (the
        /// longest a bisection found), where one was found.
        closes: Option<f64>,
    },
    /// η so large that the ε the theorem gives is not a finite number.
    EpsilonInfinite { at: Span, eta: f64 },
    /// With η given, ε and the region R it needs did not settle (κ on a larger R is smaller).
    EpsilonUnsettled { at: Span, epsilon: f64 },
    /// With η given, the rounds of settling ε grew R until a proof on it failed (the errors
    /// that follow): per round the guess of ε, R's box, the κ proven on it and the ε it needs.
    NoFixedPoint {
        at: Span,
        rounds: Vec<SettlingRound>,
        failed_at: f64,
    },
    /// τd ≤ ln μ / κ: Thm 4.2 does not apply.
    DwellTooShort {
        at: Span,
        tau_d: f64,
        bound: f64,
        smallest: f64,
    },
    /// Multiple certificates (μ > 1) without a dwell time.
    DwellRequired {
        at: Span,
        mu: f64,
        bound: f64,
        smallest: f64,
    },

    // ---- precision ------------------------------------------------------------------------
    /// η is larger than the theorem allows for the given ε.
    EtaTooLarge {
        at: Span,
        epsilon_at: Span,
        theorem: &'static str,
        eta: f64,
        max_eta: f64,
        min_epsilon: f64,
    },
    /// `precision` gives neither ε nor η.
    NoPrecision { at: Span },
    /// `epsilon auto` without η and without a nonlinear mode: nothing to search.
    EpsilonAutoAffine { at: Span },
    /// `epsilon auto`: no ε of the search was accepted; per ε tried, the code of the diagnostic
    /// that refused it; the diagnostics that follow are those of ε = `shown`.
    EpsilonSearchFailed {
        at: Span,
        tried: Vec<(f64, &'static str)>,
        shown: f64,
    },

    // ---- sets ---------------------------------------------------------------------------
    /// An interval whose lower bound exceeds its upper bound.
    InvertedInterval { at: Span, lo: f64, hi: f64 },
    /// A safe or target box not contained in the domain, or an avoid box disjoint from it.
    OutsideDomain {
        at: Span,
        domain: Span,
        what: &'static str,
        disjoint: bool,
    },
    /// No lattice point of the target is in safe ∖ avoid.
    TargetUnsafe { at: Span, spacing: f64 },
    /// Two target statements of different kinds (`reach`, `stay`, `recur`): one objective each.
    TwoObjectives {
        at: Span,
        first: Span,
        kinds: (&'static str, &'static str),
    },
    /// A box that contains no lattice point.
    NoLatticePoint {
        at: Span,
        what: &'static str,
        spacing: f64,
    },
    /// The abstraction is estimated to need more memory than the budget allows.
    MemoryBudget {
        at: Span,
        estimate: u128,
        budget: u128,
        states: u128,
    },
    /// `--abstraction implicit` for a system the implicit abstraction does not cover.
    ImplicitInapplicable { at: Span, why: String },
    /// `mpirun` with more than one rank (or `check --ranks K`) for a spec the distributed
    /// synthesis does not solve (issue 32: the games of Thm 4.1 on the implicit abstraction).
    /// (Outputs other than one ctrl.bin, and specs without a certificate, are refused by the CLI
    /// before the spec is checked, as a plain `error:`.)
    DistributedInapplicable { at: Span, ranks: usize, why: String },
    /// Another rank of a distributed synthesis refused or failed (this rank's own error is
    /// reported where it happened).
    RankFailed { at: Span, rank: usize, what: String },
    /// The allocator refused a buffer of `bytes` (a limit such as `ulimit -v` below what the
    /// machine has), with the whole run estimated at `estimate`.
    MemoryRefused {
        at: Span,
        bytes: u128,
        estimate: u128,
    },
    /// The synthesized controller failed `synth`'s own consistency check against the
    /// abstraction it was solved on (`synthesis::audit`): a defect of swc, nothing is written.
    Inconsistent {
        at: Span,
        /// The abstraction the game ran on ("implicit" or "stored").
        abstraction: &'static str,
        indices: Vec<i64>,
        mode: String,
        counter: Option<usize>,
        what: String,
    },
    /// The estimate exceeds the machine's RAM and swap, whatever `--max-memory` allows.
    /// Beyond what the process's own limits leave it (ulimit -v, a cgroup), whatever the budget.
    MemoryLimit {
        at: Span,
        estimate: u128,
        room: u128,
        which: &'static str,
        states: u128,
    },
    MemoryMachine {
        at: Span,
        estimate: u128,
        machine: u128,
        states: u128,
    },
    /// The lattice has more points than can be indexed or stored.
    LatticeTooLarge { at: Span, points: f64, spacing: f64 },
    /// More symbolic states than the abstraction can index.
    TooManyStates {
        at: Span,
        dwell: Option<Span>,
        states: u128,
        points: u128,
        limit: u128,
    },

    // ---- the abstraction on cells (no certificate) and input grids ---------------------
    /// What is wrong with a spec for the over-approximating abstraction on cells.
    Cells { at: Span, problem: CellsProblem },
    /// What is wrong with an input grid or its use.
    Input { at: Span, problem: InputProblem },
}

/// The facts of an [`Error::Cells`].
#[derive(Clone, Debug, PartialEq)]
pub enum CellsProblem {
    /// `precision cells` beside a certificate (`certificate`: where it is written).
    WithCertificate { certificate: Span },
    /// No certificate and no `precision cells`.
    Missing,
    /// A spec without a certificate where only the certified path runs (a library caller of
    /// `certify::check`, or a command that does not take cells yet).
    NoCertificate,
    /// ε or η without a certificate.
    LatticeParameter,
    /// A width ≤ 0 or not finite.
    NonPositive { axis: String, width: f64 },
    /// A width that does not divide the domain's extent on its axis: `count` cells would leave
    /// a remainder; `nearest` divides it into `count` (or `count + 1`) cells.
    NotDividing {
        axis: String,
        width: f64,
        extent: f64,
        nearest: f64,
        count: u64,
    },
    /// More cells than the abstraction can number.
    TooMany { cells: u128, limit: u128 },
    /// `semantics choice`: an over-approximation has successors no trajectory reaches.
    Choice,
    /// One mode may have more transitions than the tables index (2³² − 1).
    Transitions { mode: String, bound: u128 },
    /// `guarantee plant`: the cells path guarantees the boxes at sampling instants only.
    Plant,
    /// A mode's one-period enclosure could not be proven (`why`).
    Enclosure { mode: String, why: String },
    /// The estimate is above the memory budget (`--max-memory`, or half the RAM).
    MemoryBudget { estimate: u128, budget: u128 },
    /// What the compact tables cannot hold (`why`).
    Storage { why: String },
}

/// The facts of an [`Error::Input`].
#[derive(Clone, Debug, PartialEq)]
pub enum InputProblem {
    /// A step ≤ 0 or not finite.
    Step { step: f64 },
    /// lo > hi, or an end not finite.
    Range { lo: f64, hi: f64 },
    /// More grid values than swc takes per input.
    TooMany { values: f64 },
    /// A mode names an input that no `input` statement declares.
    Unknown { name: String },
    /// A mode names the same input twice.
    Twice { name: String },
    /// Two values of a grid print alike (the mode names would collide).
    Names { name: String },
}

/// The rendered form of an [`Error`]: code, message, labelled spans, help.
#[derive(Clone, Debug)]
pub struct Diagnostic {
    pub code: &'static str,
    pub message: String,
    /// (span, label); the first one is the primary location.
    pub labels: Vec<(Span, String)>,
    pub help: Option<String>,
}

/// The numbers `not_contracting_region` gives for what would help.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct ContractionHint {
    /// Where the float rate falls to 0 on the segment from the domain's centre to the point,
    /// where it is positive at the centre: how far M contracts in that direction.
    pub edge: Option<Vec<f64>>,
    /// Outside the domain: a start box of the tubes (on the boundary of the domain ⊕ ε) whose
    /// tube meets the failing box, where one does.
    pub from: Option<Vec<(f64, f64)>>,
}

/// One round of settling ε (`Error::NoFixedPoint`): the guess of ε, R's box built for it, the κ
/// proven there and the ε it needs.
pub type SettlingRound = (f64, Vec<(f64, f64)>, f64, f64);

/// "1 entry", "2 entries".
pub fn plural(n: usize, one: &str, many: &str) -> String {
    format!("{n} {}", if n == 1 { one } else { many })
}

/// "[a, b] × [c, d]".
fn boxes(b: &[(f64, f64)]) -> String {
    b.iter()
        .map(|(lo, hi)| format!("[{}, {}]", g(*lo), g(*hi)))
        .collect::<Vec<_>>()
        .join(" × ")
}

fn g(x: f64) -> String {
    crate::numfmt::num(x)
}

/// Two numbers that must read as different (a comparison that failed): six significant digits,
/// or all of them when six would print the same text.
fn g2(a: f64, b: f64) -> (String, String) {
    let (x, y) = (g(a), g(b));
    if x == y && a != b {
        (format!("{a:?}"), format!("{b:?}"))
    } else {
        (x, y)
    }
}

/// The wording of [`Error::Cells`].
fn cells_diagnostic(at: Span, p: &CellsProblem) -> Diagnostic {
    use CellsProblem::*;
    let (code, message, label, help): (&'static str, String, String, String) = match p {
        WithCertificate { .. } => (
            "swc::cells::with_certificate",
            "`precision cells` is for specs without a certificate".into(),
            "cells of the over-approximating abstraction".into(),
            "with a certificate, give `precision epsilon = …` or `eta = …` (the bisimilar \
             lattice abstraction); for cells, remove the `lyapunov` statement or write \
             `lyapunov none`"
                .into(),
        ),
        Missing => (
            "swc::cells::missing",
            "a spec without a certificate needs the widths of its cells".into(),
            "no `cells = […]` here".into(),
            "add `cells = [w_1, …, w_n]` to `precision` (one width per state variable, each \
             dividing the domain's extent on its axis), or give a `lyapunov` certificate"
                .into(),
        ),
        NoCertificate => (
            "swc::cells::no_certificate",
            "this spec has no certificate, and this command needs one".into(),
            "the abstraction on cells (no `lyapunov` statement)".into(),
            "`swc check`, `synth`, `simulate` and `verify` take specs without a certificate; \
             for the other commands, give a `lyapunov` certificate"
                .into(),
        ),
        LatticeParameter => (
            "swc::cells::lattice_parameter",
            "ε and η need a certificate: without one, swc builds the abstraction on cells".into(),
            "ε or η without a `lyapunov` statement".into(),
            "write `precision cells = [w_1, …, w_n]`, or add a `lyapunov` certificate".into(),
        ),
        NonPositive { axis, width } => (
            "swc::cells::width",
            format!(
                "the cell width on `{axis}` is {}, not a positive number",
                g(*width)
            ),
            "this width".into(),
            "give a positive width per state variable".into(),
        ),
        NotDividing {
            axis,
            width,
            extent,
            nearest,
            count,
        } => (
            "swc::cells::not_dividing",
            format!(
                "the cell width {} does not divide the domain's extent {} on `{axis}`",
                g(*width),
                g(*extent)
            ),
            format!("{} cells would leave a remainder", g(*extent / *width)),
            format!(
                "cells cover the domain exactly: use {} ({} cells), or widen the domain",
                g(*nearest),
                crate::numfmt::count(*count as u128)
            ),
        ),
        TooMany { cells, limit } => (
            "swc::cells::too_many",
            format!(
                "{} cells: the abstraction numbers at most {}",
                crate::numfmt::count(*cells),
                crate::numfmt::count(*limit)
            ),
            "these widths".into(),
            "use wider cells or a smaller domain".into(),
        ),
        Transitions { mode, bound } => (
            "swc::cells::too_many_transitions",
            format!(
                "mode `{mode}` may have {} transitions: the abstraction numbers at most 4 294 967 295 per mode",
                crate::numfmt::count(*bound)
            ),
            "this mode".into(),
            "use wider cells, a smaller domain or a shorter sampling period (smaller reach sets)"
                .into(),
        ),
        Choice => (
            "swc::cells::choice",
            "`semantics choice` is not sound on the abstraction on cells".into(),
            "choice".into(),
            "the abstraction over-approximates: a successor cell need not be reached by any \
             trajectory, so the controller must win against every successor; remove the \
             statement (adversarial is the default)"
                .into(),
        ),
        Plant => (
            "swc::cells::plant",
            "`guarantee plant` with a reach-and-stay target is not available on cells yet".into(),
            "plant".into(),
            "on cells `guarantee plant` keeps the safe and avoid boxes at every time, but the \
             target is checked at sampling instants only: remove the statement (the boxes then \
             hold at every sampling instant), or use `reach` or `recurrence`"
                .into(),
        ),
        MemoryBudget { estimate, budget } => (
            "swc::cells::memory_budget",
            format!(
                "the abstraction on cells and the game would need about {} (an upper estimate: every row at its largest), more than the budget of {}",
                crate::numfmt::bytes(*estimate),
                crate::numfmt::bytes(*budget)
            ),
            "these cells".into(),
            "use wider cells or a smaller domain (memory grows with the cells × modes and the cells a reach set meets), or raise the budget with --max-memory".into(),
        ),
        Storage { why } => (
            "swc::cells::storage",
            format!("the abstraction on cells cannot store this: {why}"),
            "here".into(),
            "use fewer state variables, wider cells or a shorter sampling period".into(),
        ),
        Enclosure { mode, why } => (
            "swc::cells::enclosure",
            format!("no proven enclosure of one period of mode `{mode}`: {why}"),
            "this mode".into(),
            "a shorter sampling period or a smaller domain keeps the reach sets bounded".into(),
        ),
    };
    Diagnostic {
        code,
        message,
        labels: vec![(at, label)],
        help: Some(help),
    }
}

/// The wording of [`Error::Input`].
fn input_diagnostic(at: Span, p: &InputProblem) -> Diagnostic {
    use InputProblem::*;
    let (code, message, label, help): (&'static str, String, String, String) = match p {
        Step { step } => (
            "swc::input::step",
            format!(
                "the step of an input grid is {}, not a positive number",
                g(*step)
            ),
            "this step".into(),
            "give a positive step, e.g. `input v in [-1, 1] step 0.5`".into(),
        ),
        Range { lo, hi } => (
            "swc::input::range",
            format!(
                "the input range [{}, {}] is empty or unbounded",
                g(*lo),
                g(*hi)
            ),
            "this range".into(),
            "write `[lo, hi]` with finite lo ≤ hi".into(),
        ),
        TooMany { values } => (
            "swc::input::too_many",
            format!(
                "this grid has {} values: at most 255 modes in all",
                g(*values)
            ),
            "this grid".into(),
            "use a larger step".into(),
        ),
        Unknown { name } => (
            "swc::input::unknown",
            format!("no input `{name}` is declared"),
            "used as an input here".into(),
            format!("declare it: `input {name} in [lo, hi] step s`"),
        ),
        Twice { name } => (
            "swc::input::twice",
            format!("the input `{name}` is named twice"),
            "a second time here".into(),
            "name each input once".into(),
        ),
        Names { name } => (
            "swc::input::names",
            format!("two values of the grid of `{name}` print alike"),
            "this grid".into(),
            "use a step of at most six significant digits".into(),
        ),
    };
    Diagnostic {
        code,
        message,
        labels: vec![(at, label)],
        help: Some(help),
    }
}

impl Error {
    /// The mode a diagnostic is about, where it names one as its subject.
    pub fn mode_name(&self) -> Option<&str> {
        use Error::*;
        match self {
            NotDecreasing { mode, .. }
            | KappaOverclaimed { mode, .. }
            | UndefinedInRegion { mode, .. }
            | NotContractingRegion { mode, .. }
            | RegionBudget { mode, .. }
            | NoContractingMetric { mode, .. }
            | FlowErrorUnproven { mode, .. }
            | RegionUnbounded { mode, .. }
            | ModeOutOfRange { mode, .. }
            | FlowOutOfRange { mode, .. } => Some(mode),
            _ => None,
        }
    }

    /// Where the error points first.
    pub fn span(&self) -> Span {
        self.describe()
            .labels
            .first()
            .map(|l| l.0)
            .unwrap_or_default()
    }

    /// The one place where errors are worded.
    pub fn describe(&self) -> Diagnostic {
        use Error::*;
        let d =
            |code, message: String, labels: Vec<(Span, String)>, help: Option<String>| Diagnostic {
                code,
                message,
                labels,
                help,
            };
        match self {
            NotUtf8 { at } => d(
                "swc::syntax::utf8",
                "the spec is not UTF-8 text".into(),
                vec![(*at, "invalid UTF-8 starts here".into())],
                Some("save the file as UTF-8".into()),
            ),
            Syntax {
                at,
                expected,
                found,
                hint,
            } => {
                let list = match expected.len() {
                    0 => "a statement".to_string(),
                    1 => expected[0].clone(),
                    _ => format!(
                        "{} or {}",
                        expected[..expected.len() - 1].join(", "),
                        expected[expected.len() - 1]
                    ),
                };
                d(
                    "swc::syntax",
                    format!("syntax error: expected {list}, found {found}"),
                    vec![(*at, format!("expected {list}"))],
                    Some(
                        hint.unwrap_or("docs/language.md lists every statement with an example")
                            .into(),
                    ),
                )
            }
            NameTooLong { at, bytes, limit } => d(
                "swc::name::too_long",
                format!("this name is {bytes} bytes long, more than the {limit} a name may have"),
                vec![(*at, "this name".into())],
                Some(format!("names go into every artifact (C strings, CSV headers, file names): use a name of at most {limit} characters")),
            ),
            TooDeep { at, limit } => d(
                "swc::syntax::too_deep",
                format!("brackets or operators nested more than {limit} deep"),
                vec![(*at, "nesting exceeds the limit here".into())],
                Some("write the expression less deeply: a constant part can move into a `const` definition; a part that uses the state cannot (swc has no intermediate variables), so expand or simplify it".into()),
            ),
            // Deep by nesting (sqrt(1 + sqrt(1 + …))) rather than by a chain of operators: the
            // chain's advice (brackets) would only add levels.
            TooLongChain { at, limit, calls } if *calls >= *limit / 8 => d(
                "swc::syntax::too_deep",
                format!("this expression is more than {limit} levels deep: {calls} nested function calls, each one level, and the operators inside them"),
                vec![(*at, "this expression".into())],
                Some("nest fewer calls: swc accepts at most 128 levels, and a function of the state cannot be split into `const` definitions (they hold constants only); simplify or expand the nested part".into()),
            ),
            TooLongChain { at, limit, .. } => d(
                "swc::syntax::too_deep",
                format!("this expression is more than {limit} operations deep: each operator of a chain like `a + b + c + …` is one level"),
                vec![(*at, "this expression".into())],
                Some("group the chain in brackets — `(a + … + m) + (n + … + z)` is as deep as its longest group — or split it with `const` definitions".into()),
            ),
            UnknownName {
                at,
                name,
                suggestion,
            } => d(
                "swc::name::unknown",
                format!("unknown name `{name}`"),
                vec![(*at, "not a constant, state variable or built-in".into())],
                Some(match suggestion {
                    Some(s) => format!("did you mean `{s}`?"),
                    None => format!(
                        "define it with `const {name} = …` (a constant may use only constants \
                         defined before it), or declare it in `state`"
                    ),
                }),
            ),
            NotAState { at, name } => d(
                "swc::name::not_a_state",
                format!("`{name}` is not a state variable"),
                vec![(*at, "`der` needs a state variable".into())],
                Some(format!("declare it in `state` (e.g. `state …, {name}`), or fix the name")),
            ),
            UnknownMode { at, name } => d(
                "swc::name::unknown_mode",
                format!("unknown mode `{name}`"),
                vec![(*at, "no `mode` declares this name".into())],
                Some("certificates name the modes declared with `mode NAME { … }`".into()),
            ),
            Duplicate {
                at,
                first,
                what,
                name,
            } => d(
                "swc::name::duplicate",
                format!("{what} `{name}` is given twice"),
                vec![(*at, "given again here".into()), (*first, "first given here".into())],
                Some(if *what == "statement" {
                    "remove one of them: each statement may appear once".to_string()
                } else if *what == "name" {
                    "a name means one thing: rename the constant or the state variable".to_string()
                } else {
                    format!("remove one of them, or rename one {what}")
                }),
            ),
            UnknownFunction { at, name } => d(
                "swc::expr::unknown_function",
                format!("unknown function `{name}`"),
                vec![(*at, "not a built-in function".into())],
                Some("the functions are sqrt exp log sin cos tan tanh abs min max".into()),
            ),
            Arity {
                at,
                name,
                expected,
                found,
            } => d(
                "swc::expr::arity",
                format!("`{name}` takes {expected}, found {found}"),
                vec![(*at, format!("{} given", plural(*found, "argument", "arguments")))],
                None,
            ),
            NonFinite { at, value } => d(
                "swc::expr::non_finite",
                if value.is_nan() {
                    "this expression is not a number (NaN)".to_string()
                } else {
                    format!("this expression evaluates to {}", g(*value))
                },
                vec![(*at, format!("= {}", g(*value)))],
                Some(
                    "every value must be a finite number: check for division by zero, \
                     log or sqrt of a negative number, or overflow"
                        .into(),
                ),
            ),
            NotConstant { at, name } => d(
                "swc::expr::not_constant",
                format!("state variable `{name}` cannot appear here"),
                vec![(*at, "only constants are allowed here".into())],
                Some(
                    "state variables may appear only on the right-hand side of `der` equations"
                        .into(),
                ),
            ),
            NotPositive { at, what, value } => d(
                "swc::value::not_positive",
                format!("{what} must be positive, found {}", g(*value)),
                vec![(*at, format!("= {}", g(*value)))],
                Some(format!("make {what} greater than zero")),
            ),
            RobustInfeasible {
                at,
                epsilon_at,
                what,
                term,
                room,
                epsilon,
                exact,
            } => d(
                if *what == "disturbance" {
                    "swc::disturbance::too_large"
                } else {
                    "swc::measurement::too_large"
                },
                format!(
                    "the {what} leaves no room for a lattice at ε = {}: its term {} is not below {}",
                    g(*epsilon),
                    g(*term),
                    g(*room)
                ),
                vec![
                    (*at, format!("the {what}: {}", g(*term))),
                    (*epsilon_at, format!("ε = {}", g(*epsilon))),
                ],
                Some(if *what == "disturbance" {
                    format!(
                        "the theorem needs η + e + d/γ ≤ f₁·ε (d the {what}'s effect over one period, printed by `swc check` when it holds); at this ε {} {}× this box would leave some η > 0: shrink the box, give a larger ε, or a certificate with a larger κ",
                        if *exact { "at most" } else { "about (κ and R as proven at this size)" },
                        g((room / term).max(0.0))
                    )
                } else {
                    format!(
                        "the initial relation needs max(η + e, ρ) + ‖z‖ ≤ (α/ᾱ)·ε; at this ε at most {}× this error would leave some η > 0: measure more precisely or give a larger ε",
                        g((room / term).max(0.0))
                    )
                }),
            ),
            PlantMargin { at, what, margin } if margin.is_finite() => d(
                "swc::set::plant_margin",
                format!(
                    "{what} shrunk by {} (what `guarantee plant` needs) is empty",
                    g(*margin)
                ),
                vec![(*at, format!("narrower than 2 × {}", g(*margin)))],
                Some("`guarantee plant` keeps the plant in the box at every time: the symbolic states must stay ε + δ inside it (ε the precision, δ the plant's excursion within a period from the written safe boxes ⊕ ε; without `guarantee plant`, `swc check` prints ε and a δ over the safe lattice points, at most this one). Widen the box, choose a smaller ε or a shorter sampling period, or use `guarantee lattice` (the paper's meaning)".into()),
            ),
            PlantMargin { at, what, .. } => d(
                "swc::set::plant_margin",
                format!("`guarantee plant` needs a bound on the excursion within a period: {what}"),
                vec![(*at, "here".into())],
                Some("use `guarantee lattice` (the paper's meaning), or a shorter sampling period".into()),
            ),
            NegativeBound { at, what, value } => d(
                "swc::value::negative",
                format!("{what} must be zero or more, found {}", g(*value)),
                vec![(*at, format!("= {}", g(*value)))],
                Some("a bound on |x̂_i − x_i| is a size: write 0 for an axis measured exactly".into()),
            ),
            DimensionMismatch {
                at,
                what,
                expected,
                found,
            } => d(
                "swc::shape::dimension",
                format!("{what} has the wrong size: expected {expected}, found {found}"),
                vec![(*at, format!("{found}, expected {expected}"))],
                Some("sizes follow the `state` declaration: n state variables give n×n matrices, n-vectors and n-dimensional boxes".into()),
            ),
            RaggedMatrix {
                at,
                row,
                expected,
                found,
            } => d(
                "swc::shape::ragged",
                format!(
                    "row {row} has {}, but the first row has {}",
                    plural(*found, "entry", "entries"),
                    plural(*expected, "entry", "entries")
                ),
                vec![(*at, plural(*found, "entry", "entries"))],
                Some("every row of a matrix has the same number of entries".into()),
            ),
            MissingEquation { at, mode, state } => d(
                "swc::mode::missing_equation",
                format!("mode `{mode}` has no equation for `{state}`"),
                vec![(*at, format!("`der {state} = …` is missing in this mode"))],
                Some(format!(
                    "add `der {state} = …` (write `der {state} = 0` for a constant state)"
                )),
            ),
            MixedDynamics { at, mode } => d(
                "swc::mode::mixed",
                format!("mode `{mode}` mixes `der` equations and matrices, or gives `b` without `A`"),
                vec![(*at, "here".into())],
                Some("give a mode either as `der x = …` equations or as `A = [[…]]` with an optional `b = […]`".into()),
            ),
            Cells { at, problem } => cells_diagnostic(*at, problem),
            Input { at, problem } => input_diagnostic(*at, problem),
            TooManyModes { at, count } => d(
                "swc::mode::too_many",
                format!("{count} modes: swc supports at most 255"),
                vec![(*at, "the 256th mode".into())],
                Some("merge modes, or split the problem".into()),
            ),
            EmptyMode { at, mode } => d(
                "swc::mode::empty",
                format!("mode `{mode}` has no dynamics"),
                vec![(*at, "empty mode".into())],
                Some("add one `der x = …` equation per state variable, or `A = [[…]]`".into()),
            ),
            Missing { at, what, example } => d(
                "swc::spec::missing",
                format!("the spec has no {what}"),
                vec![(*at, format!("this spec needs a {what}"))],
                Some(format!("add a line such as `{example}`")),
            ),
            CertificateShape { at, common, modes } => d(
                "swc::certificate::shape",
                if *common {
                    "a common certificate has one matrix `M = …`, not one per mode".into()
                } else {
                    format!("multiple certificates need one matrix per mode (`M[p] = …` for each of the {modes} modes)")
                },
                vec![(*at, "here".into())],
                Some(if *common {
                    "write `M = [[…]]`, or use `lyapunov multiple quadratic { M[1] = …; M[2] = … }`".into()
                } else {
                    "write `M[p] = [[…]]` for every mode p, or use `lyapunov common quadratic { M = … }`".into()
                }),
            ),
            MissingModeCertificate { at, mode } => d(
                "swc::certificate::missing_mode",
                format!("no certificate matrix for mode `{mode}`"),
                vec![(*at, format!("`M[{mode}] = …` is missing"))],
                Some(format!("add `M[{mode}] = [[…]]` to the certificate")),
            ),
            AutoUnavailable { at } => d(
                "swc::certificate::auto_unavailable",
                "certificate search (`auto`) is not available in this build".into(),
                vec![(*at, "needs the semidefinite-programming search".into())],
                Some("rebuild with `cargo build --release --features sdp` (after `apt-get install -y libopenblas-dev`), or give the matrix yourself: `lyapunov common quadratic { M = [[…]] }`".into()),
            ),
            NoCommonCertificate {
                at,
                modes,
                smallest_dwell,
            } => d(
                "swc::certificate::no_common",
                format!(
                    "no common quadratic certificate exists for modes {}",
                    modes.join(" and ")
                ),
                vec![(*at, "the LMIs are infeasible for every κ > 0 tried".into())],
                Some(match smallest_dwell {
                    Some(d) => format!(
                        "use multiple certificates with a dwell time: `lyapunov multiple quadratic auto` and `dwell {}` (or longer)",
                        g(*d)
                    ),
                    None => "no multiple certificates were found either: check the modes' stability".into(),
                }),
            ),
            NoCertificate { at } => d(
                "swc::certificate::none_found",
                "no multiple quadratic certificates found (μ² ≤ 10⁴, any κ > 0)".into(),
                vec![(*at, "the LMIs are infeasible".into())],
                Some("the modes may need non-quadratic certificates; give M yourself if you have one".into()),
            ),
            SolverFailed { at, detail } => d(
                "swc::certificate::solver_failed",
                format!("the SDP solver failed: {detail}"),
                vec![(*at, "while searching this certificate".into())],
                Some("rescale the state variables (badly scaled dynamics make the SDP ill-conditioned), or give M yourself".into()),
            ),
            NotSymmetric {
                at,
                other,
                i,
                j,
                mij,
                mji,
            } => d(
                "swc::certificate::not_symmetric",
                format!(
                    "M is not symmetric: M[{i}][{j}] = {} but M[{j}][{i}] = {}",
                    g(*mij),
                    g(*mji)
                ),
                vec![
                    (*at, format!("M[{i}][{j}] = {}", g(*mij))),
                    (*other, format!("M[{j}][{i}] = {}", g(*mji))),
                ],
                Some("V(x,y) = √((x−y)ᵀM(x−y)) needs a symmetric M: make the two entries equal".into()),
            ),
            NotPositiveDefinite {
                at,
                lambda_min,
                resolution: None,
            } => d(
                "swc::certificate::not_positive_definite",
                format!("M is not positive definite: its smallest eigenvalue is {}", g(*lambda_min)),
                vec![(*at, format!("λmin = {}", g(*lambda_min)))],
                Some("V must be a norm (eq. 2.1 needs α(s) = √λmin(M)·s > 0): choose M with positive eigenvalues".into()),
            ),
            NotPositiveDefinite {
                at,
                resolution: Some(r),
                ..
            } => d(
                "swc::certificate::not_positive_definite",
                "M could not be proven positive definite: it is too ill-conditioned to tell in double precision".into(),
                vec![(*at, format!("its smallest eigenvalue is within ±{} of 0 (what f64 can resolve for entries this large): its sign cannot be proven", g(*r)))],
                Some("V must be a norm with a provable α (eq. 2.1): rescale the state variables (or M) so that M's eigenvalues lie within about 10¹² of each other, or check that M is not singular".into()),
            ),
            ModeOutOfRange { at, mode, largest } => d(
                "swc::mode::out_of_range",
                format!(
                    "mode `{mode}` has an entry of {} in A or b: the theorem's conditions cannot be evaluated in double precision at this scale",
                    g(*largest)
                ),
                vec![(*at, format!("max |entry| = {}, above 10¹⁵⁰", g(*largest)))],
                Some("rescale the time unit (one 10ᵏ times shorter divides A and b by 10ᵏ and multiplies the sampling period by 10ᵏ) or the state variables".into()),
            ),
            CertificateOutOfRange { at, largest } => d(
                "swc::certificate::out_of_range",
                format!(
                    "M's largest entry is {}: its eigenvalues cannot be computed in double precision at this scale",
                    g(*largest)
                ),
                vec![(*at, format!("max |M_ij| = {}, outside [10⁻¹⁵⁰, 10¹⁵⁰]", g(*largest)))],
                Some("V = √((x−y)ᵀM(x−y)) and the theorems' conditions are unchanged when every M is divided by the same constant: divide M (every M[p]) by about its largest entry".into()),
            ),
            NotDecreasing {
                at,
                certificate,
                mode,
                kappa,
            } => d(
                "swc::certificate::not_decreasing",
                if *kappa > 0.0 {
                    // The float estimate is positive, but no κ > 0 could be proven: the margin
                    // is below the rounding of the inputs (docs/theory.md, "Tolerances").
                    format!(
                        "the certificate is not proven to decrease along mode `{mode}`: κ > 0 not proven (estimate {}, within rounding of 0)",
                        g(*kappa)
                    )
                } else {
                    format!(
                        "the certificate does not decrease along mode `{mode}`: κ = {} ≤ 0",
                        g(*kappa)
                    )
                },
                vec![
                    (
                        *at,
                        if *kappa > 0.0 {
                            format!("κ_{mode} > 0 not proven (estimate {})", g(*kappa))
                        } else {
                            format!("κ_{mode} = {} (needs > 0)", g(*kappa))
                        },
                    ),
                    (*certificate, "for this certificate".into()),
                ],
                Some(format!(
                    "eq. (2.2) needs AᵀM + MA ⪯ −2κM with κ > 0 for every mode; mode `{mode}` is not \
                     contracting in this metric: choose another M, or use multiple certificates with a dwell time"
                )),
            ),
            KappaOverclaimed {
                at,
                mode,
                claimed,
                actual,
            } => d(
                "swc::certificate::kappa_overclaimed",
                {
                    let (c, a) = g2(*claimed, *actual);
                    format!("claimed κ = {c} is larger than the true rate of mode `{mode}`, {a}")
                },
                vec![(
                    *at,
                    format!("mode `{mode}` only achieves κ = {}", g2(*claimed, *actual).1),
                )],
                Some(format!(
                    "claim at most κ = {} (or remove the claim: swc computes κ itself)",
                    crate::numfmt::floor_sig(*actual, 6)
                )),
            ),
            UndefinedInRegion {
                at,
                mode,
                what,
                region,
                from: None,
            } => d(
                "swc::mode::undefined_in_region",
                format!("mode `{mode}`: {what} somewhere in the region the plant can visit"),
                vec![(*at, format!("{what} on {}", boxes(region)))],
                Some(format!(
                    "the right-hand side must be defined and smooth on R (the domain inflated by ε and by one sampling period of motion, here {}); shrink the domain, ε or the sampling period, or rewrite the term so that it is defined there",
                    boxes(region)
                )),
            ),
            UndefinedInRegion {
                at,
                mode,
                what,
                region,
                from: Some(from),
            } => d(
                "swc::mode::undefined_in_region",
                format!("mode `{mode}`: {what} somewhere in the region the plant can visit"),
                vec![(*at, format!("{what} on {}, which the plant may reach within one sampling period from {}", boxes(region), boxes(from)))],
                Some(format!(
                    "the right-hand side must be defined wherever the plant can get within a period from the domain ⊕ ε; from {} (part of it) the enclosure of the trajectories reaches {}: shrink the domain there, ε or the sampling period, or rewrite the term so that it is defined there",
                    boxes(from),
                    boxes(region)
                )),
            ),
            NotContractingRegion {
                at,
                certificate,
                mode,
                region_box,
                point,
                margin,
                unstable,
                in_domain,
                hint,
            } => d(
                "swc::certificate::not_contracting_region",
                format!(
                    "mode `{mode}` does not contract in the certificate's metric at x = ({}): the largest rate there is κ = {}",
                    point.iter().map(|x| g(*x)).collect::<Vec<_>>().join(", "),
                    g(*margin)
                ),
                vec![
                    (*at, format!("mode `{mode}` fails near x = ({}), in the box {}", point.iter().map(|x| g(*x)).collect::<Vec<_>>().join(", "), boxes(region_box))),
                    (*certificate, "the metric M".into()),
                ],
                Some(match unstable {
                    Some(re) => format!(
                        "the Jacobian at x has an eigenvalue with real part {} ≥ 0: no metric contracts there, so no other M helps; {}",
                        g(*re),
                        if *in_domain {
                            "exclude x from the domain"
                        } else {
                            "x lies outside the domain, where the plant gets within a period from the domain ⊕ ε: a smaller domain, ε or sampling period keeps it away"
                        }
                    ),
                    None => {
                        let pt = |x: &[f64]| x.iter().map(|v| g(*v)).collect::<Vec<_>>().join(", ");
                        let reach = match (in_domain, &hint.from) {
                            (true, _) => "x lies in the domain".to_string(),
                            (false, Some(b)) => format!(
                                "x lies outside the domain; the tube of one period from {} reaches its box",
                                boxes(b)
                            ),
                            (false, None) => "x lies outside the domain, in the region R the plant may reach within one period from the domain ⊕ ε".to_string(),
                        };
                        let extent = hint.edge.as_ref().map_or(String::new(), |e| {
                            format!("; M contracts from the domain's centre up to about ({}) on the way to x", pt(e))
                        });
                        format!(
                            "J(z)ᵀM + MJ(z) ⪯ −2κM must hold with κ > 0 at every z of R: {reach}{extent}. {}",
                            if *in_domain {
                                "Exclude x from the domain, or choose another M (`lyapunov … auto` searches one)"
                            } else {
                                "A smaller domain, ε or sampling period that keeps the plant short of that point helps, or another M (`lyapunov … auto` searches one)"
                            }
                        )
                    }
                }),
            ),
            RegionBudget {
                at,
                mode,
                evaluated,
                region_box,
                point,
                margin,
                region,
            } => d(
                "swc::certificate::region_budget",
                format!(
                    "the contraction of mode `{mode}` on the region {} was not proven within {evaluated} boxes",
                    boxes(region)
                ),
                vec![(
                    *at,
                    format!(
                        "still unproven: the box {} (rate {} at its centre ({}))",
                        boxes(region_box),
                        g(*margin),
                        point.iter().map(|x| g(*x)).collect::<Vec<_>>().join(", ")
                    ),
                )],
                Some("the mode contracts only barely there, or the interval bounds are too coarse: choose an M with more margin, or shrink the domain, ε or the sampling period".into()),
            ),
            NoContractingMetric {
                at,
                certificate,
                mode,
                point,
                abscissa,
                in_domain,
            } => d(
                "swc::certificate::no_contracting_metric",
                format!(
                    "no certificate exists for mode `{mode}`: its Jacobian at x = ({}) has an eigenvalue with real part {} ≥ 0, and no metric contracts there",
                    point.iter().map(|x| g(*x)).collect::<Vec<_>>().join(", "),
                    g(*abscissa)
                ),
                vec![
                    (*at, format!("mode `{mode}` is unstable near x")),
                    (*certificate, "the search needs a contracting metric on all of the region R the plant visits".into()),
                ],
                Some(if *in_domain {
                    "exclude x from the domain (incremental stability must hold on all of it)".into()
                } else {
                    "x lies outside the domain, where the plant gets within a period from the domain ⊕ ε: a smaller domain, ε or sampling period keeps it away".into()
                }),
            ),
            FlowErrorUnproven {
                at,
                mode,
                what,
                bound,
                eta,
            } => d(
                "swc::mode::flow_error_unproven",
                match what {
                    Some(w) => format!("the flow error of mode `{mode}` cannot be bounded: {w} on the region the plant can visit"),
                    None => format!(
                        "the flow error of mode `{mode}` cannot be proven small: the best bound is e = {} against η ≈ {}",
                        g(*bound),
                        g(*eta)
                    ),
                },
                vec![(*at, format!("mode `{mode}`"))],
                Some("the Taylor integrator's error bound holds where the right-hand side is smooth on the region R; shorten the sampling period, shrink the domain, or choose a larger η".into()),
            ),
            RegionUnbounded {
                at,
                sampling,
                mode,
                closes,
            } => d(
                "swc::time::region_unbounded",
                format!("no box around the domain holds one sampling period of motion of mode `{mode}`"),
                vec![
                    (*at, match closes {
                        Some(_) => format!("the trajectories of mode `{mode}` may leave every bounded box within a period"),
                        None => format!("the speed of mode `{mode}` grows with the box"),
                    }),
                    (*sampling, "over this sampling period".into()),
                ],
                Some(match closes {
                    Some(t) => format!(
                        "nonlinear modes are certified on a region R that holds every trajectory of one period from the domain inflated by ε: the reach tubes close at a sampling period of {} (the longest a bisection found): shorten it to that, or shrink the domain",
                        crate::numfmt::bound(*t, 3, crate::numfmt::Toward::Down)
                    ),
                    None => "nonlinear modes are certified on a region R that holds every trajectory of one period from the domain inflated by ε: shorten the sampling period or shrink the domain".into(),
                }),
            ),
            EpsilonInfinite { at, eta } => d(
                "swc::precision::not_finite",
                format!("η = {} gives no finite ε: (η + e)/f overflows", g(*eta)),
                vec![(*at, "the derived ε would be ∞".into())],
                Some("choose a smaller η (the lattice spacing), well below the size of the domain".into()),
            ),
            NoFixedPoint {
                at,
                rounds,
                failed_at,
            } => {
                let steps: Vec<String> = rounds
                    .iter()
                    .map(|(guess, r, kappa, needed)| {
                        format!(
                            "ε {} → R {} → κ {} → ε {}",
                            g(*guess),
                            boxes(r),
                            g(*kappa),
                            g(*needed)
                        )
                    })
                    .collect();
                d(
                    "swc::precision::no_fixed_point",
                    format!(
                        "with this η, ε and the region R do not settle: {}; then ε {}, on a larger R, fails (below)",
                        steps.join("; "),
                        g(*failed_at)
                    ),
                    vec![(*at, "η given without ε".into())],
                    Some("ε = (η + e)/f grows with R and R with ε: a shorter sampling period, a smaller domain or a smaller η (a finer lattice) lets them settle; or give ε and see which proof fails".into()),
                )
            }
            EpsilonUnsettled { at, epsilon } => d(
                "swc::precision::epsilon_unsettled",
                format!("with this η, ε and the region it needs do not settle (last ε = {})", g(*epsilon)),
                vec![(*at, "η given without ε".into())],
                Some("give ε (then the region is fixed), or a smaller η".into()),
            ),
            FlowOutOfRange {
                at,
                sampling,
                mode,
                norm,
            } => d(
                "swc::time::flow_out_of_range",
                format!(
                    "the flow of mode `{mode}` over one sampling period cannot be computed: ‖[A b]‖·τs = {} exceeds 10³⁰",
                    g(*norm)
                ),
                vec![
                    (*at, format!("mode `{mode}`")),
                    (*sampling, "over this sampling period".into()),
                ],
                Some("the matrix exponential is not computed reliably at this scale: rescale the state or time units, or choose a sampling period closer to the modes' time constants".into()),
            ),
            DwellTooLong { at, steps } => d(
                "swc::time::dwell_too_long",
                format!(
                    "dwell time of N = τd/τs = {} periods: swc counts at most 2³² − 1 periods",
                    g(*steps)
                ),
                vec![(*at, format!("N = {}", g(*steps)))],
                Some("the dwell-time abstraction has lattice points × modes × N states: choose a dwell time of a few periods".into()),
            ),
            EtaNotPositive {
                at,
                factor_epsilon,
                flow_error,
                offset,
                width,
            } => d(
                "swc::value::not_positive",
                if flow_error.is_finite() {
                    format!(
                        "the derived η = f·ε − e is not positive: f·ε = {} and e = {}",
                        g(*factor_epsilon),
                        g(*flow_error)
                    )
                } else {
                    format!(
                        "no η can be derived: the flow error e cannot be bounded at this scale (its bound overflows f64), against f·ε = {}",
                        g(*factor_epsilon)
                    )
                },
                vec![(*at, "this ε".into())],
                Some(if !flow_error.is_finite() {
                    format!(
                        "the flow error bound overflows: the domain's coordinates (up to {}) are beyond what the flow's f64 arithmetic can bound; rescale the state variables (other units) so that the domain's coordinates are moderate",
                        g(*offset)
                    )
                } else if *flow_error > *factor_epsilon && *offset > 1e3 * width.max(f64::MIN_POSITIVE) {
                    format!(
                        "e = {} is floating-point rounding at coordinates up to {}, where the domain is only {} wide: shift the state variables so that the domain lies near 0 (for example x − {} instead of x)",
                        g(*flow_error),
                        g(*offset),
                        g(*width),
                        g(*offset)
                    )
                } else if *factor_epsilon > 0.0 && *factor_epsilon < *flow_error * 1e-3 {
                    "the theorem's factor f is tiny (κ is small against 1/τs, e.g. a small claimed `kappa`, or μ close to its bound): raise κ, the dwell time or ε".into()
                } else {
                    "ε is below the flow's numerical error: choose a larger ε".into()
                }),
            ),
            DwellNotMultiple { at, tau_d, tau_s } => d(
                "swc::time::dwell_not_multiple",
                format!(
                    "dwell time τd = {} is not an integer multiple of the sampling period τs = {}",
                    g(*tau_d),
                    g(*tau_s)
                ),
                vec![(*at, format!("τd / τs = {}", g(tau_d / tau_s)))],
                Some({
                    let lower = (tau_d / tau_s).floor().max(1.0) * tau_s;
                    let upper = (tau_d / tau_s).ceil().max(1.0) * tau_s;
                    if lower == upper {
                        format!("Sec. 4.2 assumes τd = N·τs with N ≥ 1: use dwell {}", g(lower))
                    } else {
                        format!(
                            "Sec. 4.2 assumes τd = N·τs: use dwell {} or dwell {}",
                            g(lower),
                            g(upper)
                        )
                    }
                }),
            ),
            DwellTooShort {
                at,
                tau_d,
                bound,
                smallest,
            } => d(
                "swc::time::dwell_too_short",
                format!(
                    "dwell time τd = N·τs = {} is not larger than ln μ / κ = {}",
                    g2(*tau_d, *bound).0,
                    g2(*tau_d, *bound).1
                ),
                vec![(*at, format!("needs N·τs > {}", g2(*tau_d, *bound).1))],
                Some(format!(
                    "Thm 4.2 needs τd > ln μ / κ: the smallest admissible multiple of τs is dwell {}",
                    g(*smallest)
                )),
            ),
            DwellRequired {
                at,
                mu,
                bound,
                smallest,
            } => d(
                "swc::time::dwell_required",
                format!(
                    "multiple certificates (μ = {}) need a dwell time larger than ln μ / κ = {}",
                    g(*mu),
                    g(*bound)
                ),
                vec![(*at, "multiple certificates".into())],
                Some(format!(
                    "Thm 4.2 applies only with a dwell time: add `dwell {}` (the smallest admissible multiple of τs)",
                    g(*smallest)
                )),
            ),
            EtaTooLarge {
                at,
                epsilon_at,
                theorem,
                eta,
                max_eta,
                min_epsilon,
            } => d(
                "swc::precision::eta_too_large",
                format!(
                    "η = {} is larger than Thm {theorem} allows for this ε (η ≤ {})",
                    g(*eta),
                    g(*max_eta)
                ),
                vec![
                    (*at, format!("η = {}", g(*eta))),
                    (*epsilon_at, "for this ε".into()),
                ],
                Some(format!(
                    "choose η ≤ {} or ε ≥ {} (or give only one of them and let swc derive the other)",
                    crate::numfmt::floor_sig(*max_eta, 6),
                    crate::numfmt::ceil_sig(*min_epsilon, 6)
                )),
            ),
            NoPrecision { at } => d(
                "swc::precision::missing",
                "`precision` needs ε or η".into(),
                vec![(*at, "here".into())],
                Some("write `precision epsilon = 0.026` or `precision eta = …`".into()),
            ),
            EpsilonAutoAffine { at } => d(
                "swc::precision::epsilon_auto_affine",
                "`epsilon auto` has nothing to search here: with affine modes only, η = f·ε − e grows with ε, so the lattice only shrinks as ε grows".into(),
                vec![(*at, "ε left to the search".into())],
                Some("give the precision the controller must keep: `precision epsilon = …` (or the lattice: `precision eta = …`); the search is for nonlinear modes, whose κ falls as ε grows".into()),
            ),
            EpsilonSearchFailed { at, tried, shown } => d(
                "swc::precision::epsilon_search_failed",
                format!(
                    "no ε from {} down to {} was accepted",
                    g(tried.first().map_or(f64::NAN, |t| t.0)),
                    g(tried.last().map_or(f64::NAN, |t| t.0))
                ),
                vec![(
                    *at,
                    format!(
                        "tried: {}",
                        tried
                            .iter()
                            .map(|(e, code)| format!("ε {} ({})", g(*e), code.trim_start_matches("swc::")))
                            .collect::<Vec<_>>()
                            .join(", ")
                    ),
                )],
                Some(format!(
                    "the diagnostics that follow are those of ε = {}; a shorter sampling period or a smaller domain, or a given ε, helps",
                    g(*shown)
                )),
            ),
            InvertedInterval { at, lo, hi } => d(
                "swc::set::inverted",
                format!("interval [{}, {}] is empty: its lower bound exceeds its upper bound", g(*lo), g(*hi)),
                vec![(*at, "lower bound > upper bound".into())],
                Some("write intervals as [lower, upper]".into()),
            ),
            OutsideDomain {
                at,
                domain,
                what,
                disjoint,
            } => d(
                "swc::set::outside_domain",
                if *disjoint {
                    format!("this {what} box does not meet the domain")
                } else {
                    format!("this {what} box is not inside the domain")
                },
                vec![(*at, format!("{what} box")), (*domain, "domain".into())],
                Some(if *disjoint {
                    "the abstraction exists only inside the domain: move the box, or remove it".into()
                } else {
                    format!("the abstraction exists only inside the domain: shrink the {what} box, or enlarge the domain")
                }),
            ),
            NoLatticePoint { at, what, spacing } => d(
                "swc::set::no_lattice_point",
                format!("the {what} contains no lattice point"),
                vec![(*at, format!("no point of the lattice (spacing {}) lies in here", g(*spacing)))],
                Some("enlarge the box, or choose a smaller η".into()),
            ),
            TargetUnsafe { at, spacing } => d(
                "swc::set::target_unsafe",
                "no lattice point of the target is in the safe set outside the avoid boxes: it can never be reached".into(),
                vec![(*at, format!("every lattice point here (spacing {}) is outside `safe` or inside `avoid`", g(*spacing)))],
                Some("move the target into the safe set and out of the avoid boxes (or shrink the avoid boxes)".into()),
            ),
            MemoryLimit {
                at,
                estimate,
                room,
                which,
                states,
            } => d(
                "swc::lattice::memory_limit",
                format!(
                    "the controller and the requested outputs would need about {} ({} symbolic states), more than {which} leaves this process ({})",
                    crate::numfmt::bytes(*estimate),
                    crate::numfmt::count(*states),
                    crate::numfmt::bytes(*room)
                ),
                vec![(*at, "this precision sets the lattice".into())],
                Some("choose a larger η (or ε) or a smaller domain, or run where the limit is higher; --max-memory cannot raise it".into()),
            ),
            MemoryMachine {
                at,
                estimate,
                machine,
                states,
            } => d(
                "swc::lattice::memory_machine",
                format!(
                    "the controller and the requested outputs would need about {} ({} symbolic states), more than this machine has ({} of RAM and swap)",
                    crate::numfmt::bytes(*estimate),
                    crate::numfmt::count(*states),
                    crate::numfmt::bytes(*machine)
                ),
                vec![(*at, "this precision sets the lattice".into())],
                Some("choose a larger η (or ε) or a smaller domain — memory grows like (1/η)ⁿ; --max-memory cannot raise what the machine has".into()),
            ),
            MemoryRefused {
                at,
                bytes,
                estimate,
            } => d(
                "swc::lattice::memory_refused",
                format!(
                    "the system refused {} of memory (the run was estimated at {}), so nothing was built",
                    crate::numfmt::bytes(*bytes),
                    crate::numfmt::bytes(*estimate)
                ),
                vec![(*at, "this precision sets the lattice".into())],
                Some("a limit on this process (ulimit -v, a container) or other programs leave less memory than the estimate: free memory, raise the limit, or choose a larger η (or ε)".into()),
            ),
            TwoObjectives { at, first, kinds } => d(
                "swc::set::two_objectives",
                format!("`{}` and `{}` both give a target: a spec states one objective", kinds.0, kinds.1),
                vec![(*at, format!("`{}` here", kinds.1)), (*first, format!("`{}` first given here", kinds.0))],
                Some("keep one: `reach T` (get to T), `stay T` (get to T and remain there) or `recur T` (visit T again and again); write two specs for two objectives".into()),
            ),
            MemoryBudget {
                at,
                estimate,
                budget,
                states,
            } => d(
                "swc::lattice::memory_budget",
                format!(
                    "the controller and the requested outputs would need about {} ({} symbolic states), more than the budget of {}",
                    crate::numfmt::bytes(*estimate),
                    crate::numfmt::count(*states),
                    crate::numfmt::bytes(*budget)
                ),
                vec![(*at, "this precision sets the lattice".into())],
                Some("choose a larger η (or ε) or a smaller domain — memory grows like (1/η)ⁿ — or raise the budget with --max-memory".into()),
            ),
            Inconsistent {
                at,
                abstraction,
                indices,
                mode,
                counter,
                what,
            } => d(
                "swc::synth::inconsistent",
                format!(
                    "the controller failed synth's consistency check, so it was not written: at the lattice point {indices:?}{}, {what}",
                    match counter {
                        Some(i) => format!(" in mode {mode} after {i} periods"),
                        None => String::new(),
                    }
                ),
                vec![(*at, format!("the {abstraction} abstraction of this lattice"))],
                Some(format!(
                    "this is a defect of swc, not of the spec: please report it with the spec; {}",
                    if *abstraction == "implicit" {
                        "--abstraction stored may avoid it"
                    } else {
                        "a slightly different η may avoid it"
                    }
                )),
            ),
            DistributedInapplicable { at, ranks, why } => d(
                "swc::lattice::distributed_inapplicable",
                format!("swc synth on {ranks} ranks cannot solve this spec: {why}"),
                vec![(*at, "this spec's lattice".into())],
                Some("run it on one rank (without mpirun, or mpirun -n 1): the single-process synthesis handles every spec".into()),
            ),
            RankFailed { at, rank, what } => d(
                "swc::synth::rank_failed",
                format!("rank {rank} of the distributed synthesis stopped: {what}"),
                vec![(*at, "this spec's lattice".into())],
                Some("that rank's own message says why; every rank stopped before writing, and no file was written".into()),
            ),
            ImplicitInapplicable { at, why } => d(
                "swc::lattice::implicit_inapplicable",
                format!("--abstraction implicit cannot be used here: {why}"),
                vec![(*at, "this spec's lattice".into())],
                Some("leave --abstraction at auto (or stored): the stored tables handle every spec".into()),
            ),
            TooManyStates {
                at,
                dwell,
                states,
                points,
                limit,
            } => {
                let mut labels = vec![(
                    *at,
                    format!("{} lattice points", crate::numfmt::count(*points)),
                )];
                if let Some(d) = dwell {
                    labels.push((
                        *d,
                        format!(
                            "× modes × N = {} symbolic states",
                            crate::numfmt::count(*states)
                        ),
                    ));
                }
                d(
                    "swc::lattice::too_many_states",
                    format!(
                        "the abstraction would have {} symbolic states; swc indexes at most {}",
                        crate::numfmt::count(*states),
                        crate::numfmt::count(*limit)
                    ),
                    labels,
                    Some(if dwell.is_some() {
                        "choose a shorter dwell time (the states are lattice points × modes × N) or a coarser lattice (a larger η or ε)".into()
                    } else {
                        "choose a coarser lattice (a larger η or ε) or a smaller domain (past this many states only the implicit abstraction numbers them, and it solves affine safety games without dwell time, no targets)".into()
                    }),
                )
            }
            LatticeTooLarge { at, points, spacing } => d(
                "swc::lattice::too_large",
                format!("the lattice would have {} points (spacing {})", g(*points), g(*spacing)),
                vec![(*at, "this precision".into())],
                Some("choose a larger η (or ε), or a smaller domain".into()),
            ),
        }
    }
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.describe().message)
    }
}

impl std::error::Error for Error {}

/// A diagnostic bound to its source text, ready for miette.
#[derive(Debug)]
struct Bound {
    diag: Diagnostic,
    src: miette::NamedSource<String>,
    text: String,
}

impl fmt::Display for Bound {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.diag.message)
    }
}

impl std::error::Error for Bound {}

impl miette::Diagnostic for Bound {
    fn code<'a>(&'a self) -> Option<Box<dyn fmt::Display + 'a>> {
        Some(Box::new(self.diag.code))
    }
    fn help<'a>(&'a self) -> Option<Box<dyn fmt::Display + 'a>> {
        self.diag
            .help
            .as_ref()
            .map(|h| Box::new(h) as Box<dyn fmt::Display>)
    }
    fn source_code(&self) -> Option<&dyn miette::SourceCode> {
        Some(&self.src)
    }
    fn labels(&self) -> Option<Box<dyn Iterator<Item = miette::LabeledSpan> + '_>> {
        let src = self.text.as_str();
        Some(Box::new(self.diag.labels.iter().enumerate().map(
            move |(i, (span, text))| {
                if i == 0 {
                    miette::LabeledSpan::new_primary_with_span(
                        Some(text.clone()),
                        span.source_span(src),
                    )
                } else {
                    miette::LabeledSpan::new_with_span(Some(text.clone()), span.source_span(src))
                }
            },
        )))
    }
}

/// Renders errors against their source: plain (no colour, fixed width; for golden files and
/// pipes) or with colour for a terminal.
/// What a diagnostic says with `mode`'s name taken out, and the spans of its labels but the
/// first (which points at the mode): equal for two modes that fail the same way.
fn shape(d: &Diagnostic, mode: &str) -> String {
    let quoted = format!("`{mode}`");
    let out = |t: &str| t.replace(&quoted, "`·`");
    let mut key = format!(
        "{}\u{0}{}\u{0}{}",
        d.code,
        out(&d.message),
        out(d.help.as_deref().unwrap_or(""))
    );
    for (span, label) in d.labels.iter().skip(1) {
        key.push_str(&format!("\u{0}{}:{}:{}", span.start, span.end, out(label)));
    }
    if let Some((_, first)) = d.labels.first() {
        key.push_str(&format!("\u{0}{}", out(first)));
    }
    key
}

pub fn render(errors: &[Error], name: &str, source: &str, colour: bool, width: usize) -> String {
    let theme = if colour {
        miette::GraphicalTheme::unicode()
    } else {
        miette::GraphicalTheme::unicode_nocolor()
    };
    let handler = miette::GraphicalReportHandler::new_themed(theme)
        .with_width(width)
        .with_links(false);
    let mut out = String::new();
    // A failure that several modes share (the same code, message, help and other labels but
    // for the mode's name) is shown once, naming the others (issue 35: three near-identical
    // blocks for the pendulum's three modes).
    let described: Vec<Diagnostic> = errors
        .iter()
        .take(MAX_RENDERED)
        .map(Error::describe)
        .collect();
    let shapes: Vec<Option<String>> = errors
        .iter()
        .zip(&described)
        .map(|(e, d)| e.mode_name().map(|m| shape(d, m)))
        .collect();
    let mut shown = vec![true; described.len()];
    for (i, mut diag) in described.clone().into_iter().enumerate() {
        if !shown[i] {
            continue;
        }
        if let Some(key) = &shapes[i] {
            let same: Vec<usize> = (i + 1..described.len())
                .filter(|&j| shown[j] && shapes[j].as_ref() == Some(key))
                .collect();
            if !same.is_empty() {
                let names: Vec<String> = same
                    .iter()
                    .map(|&j| {
                        shown[j] = false;
                        let (line, _) = line_col(source, described[j].labels[0].0.start);
                        format!(
                            "`{}` (line {line})",
                            errors[j].mode_name().unwrap_or_default()
                        )
                    })
                    .collect();
                let also = format!(
                    "the same holds for mode{} {}",
                    if names.len() == 1 { "" } else { "s" },
                    match names.len() {
                        1 => names[0].clone(),
                        k => format!("{} and {}", names[..k - 1].join(", "), names[k - 1]),
                    }
                );
                diag.help = Some(match diag.help {
                    Some(h) => format!("{h}\n{also}"),
                    None => also,
                });
            }
        }
        // A snippet with a very long line is shown as positions instead (miette lays a line
        // out whole, and panics past 65 535 columns): the snippet holds every line from the
        // first label's to the last one's, and one line of context on each side.
        if let Some((span, longest)) = long_line_in_snippet(&diag, source) {
            out.push_str(&plain(&diag, name, source, span, longest));
            continue;
        }
        let bound = Bound {
            diag,
            src: miette::NamedSource::new(name, source.to_string()),
            text: source.to_string(),
        };
        if handler.render_report(&mut out, &bound).is_err() {
            out.push_str(&format!("error: {}\n", bound.diag.message));
        }
    }
    if errors.len() > MAX_RENDERED {
        out.push_str(&format!(
            "… and {} more {} (fix these first; `--json` lists them all)\n",
            errors.len() - MAX_RENDERED,
            if errors.len() - MAX_RENDERED == 1 {
                "error"
            } else {
                "errors"
            }
        ));
    }
    out
}

/// Text from a file, fit to quote in a message: control characters escaped (an ESC sequence
/// or a NUL is never sent to the terminal) and at most 80 characters, the rest counted.
pub fn excerpt(s: &str) -> String {
    const SHOWN: usize = 80;
    let mut o = String::new();
    for (i, c) in s.chars().enumerate() {
        if i == SHOWN {
            o.push_str(&format!("… ({} bytes in all)", s.len()));
            break;
        }
        if c.is_control() {
            o.extend(c.escape_default());
        } else {
            o.push(c);
        }
    }
    o
}

/// At most this many diagnostics are rendered; the rest are counted.
pub const MAX_RENDERED: usize = 50;

/// Longer lines are not shown as a snippet.
const MAX_SNIPPET_LINE: usize = 400;

/// The first label's span, and the longest line's length, when the snippet miette would draw for `diag` has a line longer than
/// [`MAX_SNIPPET_LINE`]: the lines from the first label to the last, with one line of context
/// on each side.
fn long_line_in_snippet(diag: &Diagnostic, source: &str) -> Option<(Span, usize)> {
    let first = diag.labels.first()?.0;
    let b = source.as_bytes();
    let clamp = |o: u32| (o as usize).min(b.len());
    let lo = diag.labels.iter().map(|(s, _)| clamp(s.start)).min()?;
    let hi = diag.labels.iter().map(|(s, _)| clamp(s.end)).max()?;
    // Back to the start of the line before `lo`, on to the end of the line after `hi`.
    let mut start = b[..lo].iter().rposition(|&c| c == b'\n').unwrap_or(0);
    start = b[..start]
        .iter()
        .rposition(|&c| c == b'\n')
        .map_or(0, |p| p + 1);
    let mut end = b[hi..]
        .iter()
        .position(|&c| c == b'\n')
        .map_or(b.len(), |p| hi + p);
    if end < b.len() {
        end = b[end + 1..]
            .iter()
            .position(|&c| c == b'\n')
            .map_or(b.len(), |p| end + 1 + p);
    }
    let longest = b[start..end]
        .split(|&c| c == b'\n')
        .map(<[u8]>::len)
        .max()
        .unwrap_or(0);
    (longest > MAX_SNIPPET_LINE).then_some((first, longest))
}

/// The length in bytes of the line containing byte `offset`.
fn line_length(source: &str, offset: u32) -> usize {
    let b = source.as_bytes();
    let at = (offset as usize).min(b.len());
    let start = b[..at]
        .iter()
        .rposition(|&c| c == b'\n')
        .map_or(0, |p| p + 1);
    let end = b[at..]
        .iter()
        .position(|&c| c == b'\n')
        .map_or(b.len(), |p| at + p);
    end - start
}

/// A diagnostic without a source snippet: code, message, position, labels, help.
fn plain(diag: &Diagnostic, name: &str, source: &str, at: Span, longest: usize) -> String {
    let (line, column) = line_col(source, at.start);
    let own = line_length(source, at.start);
    let why = if own == longest {
        format!("a line of {own} bytes, not shown")
    } else {
        format!("its snippet would show a line of {longest} bytes: not shown")
    };
    let mut o = format!(
        "{}\n\n  × {}\n  at {name}:{line}:{column} ({why})\n",
        diag.code, diag.message
    );
    for (span, label) in &diag.labels {
        let (l, c) = line_col(source, span.start);
        o.push_str(&format!("  {l}:{c}: {label}\n"));
    }
    if let Some(h) = &diag.help {
        o.push_str(&format!("  help: {h}\n"));
    }
    o
}

/// 1-based line and column of a byte offset.
pub fn line_col(text: &str, offset: u32) -> (usize, usize) {
    let offset = (offset as usize).min(text.len());
    let before = &text.as_bytes()[..offset];
    let line = before.iter().filter(|&&b| b == b'\n').count() + 1;
    let start = before
        .iter()
        .rposition(|&b| b == b'\n')
        .map_or(0, |p| p + 1);
    let col = String::from_utf8_lossy(&before[start..]).chars().count() + 1;
    (line, col)
}
