//! The emitted C controller decides exactly as the Rust closed loop: for the coarse boost
//! converter (no dwell time) and the dwell-time example at a coarse precision, the C pair is
//! compiled with `cc -std=c99 -Wall -Wextra -Werror -pedantic -O2`, fed the sampled states x_k of
//! Rust trajectories (`simulate`, `Policy::Lazy`) from random starts, and must return the Rust
//! sample's mode — and hold the same symbolic state and counter — at every step. Starts the Rust
//! loop refuses (outside the domain, not winning) must be refused with the documented codes, and
//! bad measurements (out of the domain, not finite, far from the model, a state never set up)
//! return their error codes without disturbing the loop.

use crate::common;

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::Command;

use swc::closed_loop::controller::{Controller, Problem};
use swc::closed_loop::simulate::{Policy, StartError, simulate};
use swc::driver;

const SWC_OK: i64 = 0;
const SWC_ERR_STATE: i64 = -2;
const SWC_ERR_OUTSIDE_DOMAIN: i64 = -3;
const SWC_ERR_NOT_WINNING: i64 = -4;
const SWC_ERR_TRACKING: i64 = -7;
const SWC_REACHED: i64 = -8;

use common::Rng;

/// The driver: one command per input line, one output line per command.
/// `I x…` swc_init; `J p x…` swc_init_mode; `S x…` swc_step; `Z x…` swc_step on a zeroed
/// state. Output: the code, then (on success) the mode, the lattice indices and the counter.
const MAIN: &str = r#"#include <stdio.h>
#include <string.h>
#include "ctrl.h"

static void show(const struct swc_state *s, int r)
{
    int j;
    printf("%d", r);
    if (r >= 0 || r == SWC_REACHED) {
        printf(" %d", s->mode);
        for (j = 0; j < SWC_DIM; j++) {
            printf(" %lld", (long long)s->k[j]);
        }
        printf(" %d", s->counter);
    }
    printf("\n");
    /* One line per command, at once: a test may drive the controller in a closed loop. */
    fflush(stdout);
}

int main(void)
{
    struct swc_state s, z;
    char cmd[4];
    double x[SWC_DIM];
    int j, r, p = 0, mode;
    memset(&s, 0, sizeof s);
    memset(x, 0, sizeof x);
    /* NULL arguments are refused. */
    if (swc_init(NULL, x) != SWC_ERR_ARGUMENT || swc_step(&s, NULL, NULL) != SWC_ERR_ARGUMENT) {
        return 3;
    }
    while (scanf("%3s", cmd) == 1) {
        if (cmd[0] == 'J' && scanf("%d", &p) != 1) {
            return 2;
        }
        for (j = 0; j < SWC_DIM; j++) {
            if (scanf("%lf", &x[j]) != 1) {
                return 2;
            }
        }
        switch (cmd[0]) {
        case 'I':
            show(&s, swc_init(&s, x));
            break;
        case 'J':
            show(&s, swc_init_mode(&s, x, p));
            break;
        case 'S':
            mode = -100;
            r = swc_step(&s, x, &mode);
            if ((r >= 0 && mode != r) || (r < 0 && mode != -100)) {
                return 4;
            }
            show(&s, r);
            break;
        case 'Z':
            memset(&z, 0, sizeof z);
            show(&z, swc_step(&z, x, NULL));
            break;
        default:
            return 2;
        }
    }
    return 0;
}
"#;

use common::spec;

fn have_cc() -> bool {
    Command::new("cc").arg("--version").output().is_ok()
}

/// The flags every generated controller must compile cleanly with.
const STRICT: &[&str] = &[
    "-std=c99",
    "-Wall",
    "-Wextra",
    "-Werror",
    "-pedantic",
    "-O2",
];
/// An aggressive build (GNU mode, FMA allowed to be contracted, native CPU) that must still
/// decide identically; skipped if the compiler does not take these flags.
const AGGRESSIVE: &[&str] = &[
    "-std=gnu11",
    "-Wall",
    "-Wextra",
    "-Werror",
    "-O3",
    "-march=native",
    "-ffp-contract=fast",
];

/// Emits the pair into `dir` (once) and compiles it with the test driver and `flags`.
fn build(dir: &Path, exe: &str, flags: &[&str]) -> Result<PathBuf, String> {
    let exe = dir.join(exe);
    let out = Command::new("cc")
        .args(flags)
        .arg("-o")
        .arg(&exe)
        .arg(dir.join("main.c"))
        .arg(dir.join("ctrl.c"))
        .arg("-lm")
        .output()
        .unwrap();
    if out.status.success() {
        Ok(exe)
    } else {
        Err(String::from_utf8_lossy(&out.stderr).into_owned())
    }
}

/// Runs the driver on `input`; one output line per command.
fn run(exe: &Path, input: &str, dir: &Path) -> Vec<Vec<i64>> {
    let path = dir.join("input.txt");
    std::fs::write(&path, input).unwrap();
    let out = Command::new(exe)
        .stdin(std::fs::File::open(&path).unwrap())
        .output()
        .unwrap();
    assert!(out.status.success(), "driver exited with {:?}", out.status);
    String::from_utf8(out.stdout)
        .unwrap()
        .lines()
        .map(|l| l.split(' ').map(|v| v.parse().unwrap()).collect())
        .collect()
}

fn point(cmd: &str, x: &[f64]) -> String {
    let mut o = String::from(cmd);
    for v in x {
        let _ = write!(o, " {v:e}");
    }
    o.push('\n');
    o
}

/// What the C driver's output line must be after a successful init or step.
struct Expect {
    code: i64,
    /// (mode, lattice point coordinates, counter) when `code >= 0`.
    state: Option<(usize, Vec<f64>, usize)>,
    what: String,
}

/// The table embedded in the source, bit for bit against the controller.
fn check_table(src: &str, ctl: &Controller) -> usize {
    let start = src.find("swc_table[").unwrap();
    let body = &src[start..];
    let body = &body[body.find('{').unwrap() + 1..body.find("};").unwrap()];
    let bytes: Vec<u8> = body
        .split(',')
        .map(str::trim)
        .filter(|s| !s.is_empty())
        .map(|s| u8::from_str_radix(s.trim_start_matches("0x"), 16).unwrap())
        .collect();
    let m = ctl.modes();
    assert_eq!(bytes.len(), (ctl.states() * m).div_ceil(8));
    for s in 0..ctl.states() {
        for p in 0..m {
            let b = s * m + p;
            assert_eq!(
                bytes[b / 8] >> (b % 8) & 1 == 1,
                ctl.is_allowed(s, p),
                "state {s} mode {p}"
            );
        }
    }
    // Padding bits are zero.
    let used = ctl.states() * m;
    if used % 8 != 0 {
        assert_eq!(bytes[used / 8] >> (used % 8), 0);
    }
    assert!(src.contains(&format!("{} bytes", bytes.len())));
    bytes.len()
}

/// Random starts (some outside the domain), Rust trajectories of `steps` periods, the same
/// decisions from C. Returns the number of steps compared.
fn compare(name: &str, text: &str, runs: usize, steps: usize, seed: u64) -> usize {
    compare_with(name, text, None, None, runs, steps, seed)
}

/// [`compare`] under `semantics` (else the spec's), and with `trees`: the C controller with the
/// decision trees (issue 13) against the Rust closed loop on the controller the trees define.
fn compare_with(
    name: &str,
    text: &str,
    semantics: Option<swc::syntax::ast::Semantics>,
    trees: Option<swc::closed_loop::tree::Leaves>,
    runs: usize,
    steps: usize,
    seed: u64,
) -> usize {
    let s = driver::synthesize(text, semantics, u128::MAX, &mut |_| {}).unwrap();
    let c = &s.certified;
    let trees = trees.map(|l| swc::closed_loop::tree::build(&s.controller, l).unwrap());
    let from_trees = trees.as_ref().map(|t| t.controller(s.controller.clone()));
    let ctl = from_trees.as_ref().unwrap_or(&s.controller);
    let (h, src) = swc::emit::c::emit_with(c, &s.controller, trees.as_ref(), "ctrl.h");
    let bytes = match &trees {
        None => check_table(&src, ctl),
        Some(t) => {
            assert!(
                !src.contains("swc_table["),
                "{name}: a table beside the trees"
            );
            assert!(h.contains(&format!(
                "#define SWC_TREE_NODES {}\n",
                t.decision.nodes.len()
            )));
            assert!(h.contains(&format!(
                "#define SWC_WINNING_NODES {}\n",
                t.winning.nodes.len()
            )));
            // With a target the steps come from the steps tree, not a table of them.
            assert_eq!(t.steps.is_some(), s.controller.steps.is_some(), "{name}");
            if let Some(st) = &t.steps {
                assert!(h.contains(&format!("#define SWC_STEPS_NODES {}\n", st.nodes.len())));
                assert!(
                    !src.contains("swc_steps[SWC_STATES]"),
                    "{name}: a steps table"
                );
            }
            0
        }
    };
    assert!(h.contains(&format!("#define SWC_TABLE_BYTES {bytes}\n")));
    assert!(h.contains("#ifndef SWC_CTRL_H_INCLUDED"));
    eprintln!(
        "{name}: {} symbolic states, {} modes, table {bytes} bytes",
        ctl.states(),
        ctl.modes()
    );
    let dir = common::temp_dir(&format!("c-{name}"));
    std::fs::write(dir.join("ctrl.h"), &h).unwrap();
    std::fs::write(dir.join("ctrl.c"), &src).unwrap();
    std::fs::write(dir.join("main.c"), MAIN).unwrap();
    let exe = build(&dir, "strict", STRICT).unwrap_or_else(|e| panic!("{name}: cc failed:\n{e}"));
    let aggressive = match build(&dir, "aggressive", AGGRESSIVE) {
        Ok(exe) => Some(exe),
        Err(e) => {
            eprintln!("{name}: aggressive build skipped (cc refused {AGGRESSIVE:?}):\n{e}");
            None
        }
    };

    let dom = &c.system.domain;
    let n = dom.lo.len();
    let hs = ctl.spacing;
    let coords = |k: &[i64]| k.iter().map(|&k| k as f64 * hs).collect::<Vec<f64>>();
    let mut rng = Rng(seed);
    let mut input = String::new();
    let mut expect: Vec<Expect> = Vec::new();
    let (mut started, mut tries, mut outside, mut losing, mut compared) = (0, 0, 0, 0, 0);
    let mut tracking_tested = 0;
    let mut switches = 0;
    let mut arrivals = 0;
    while started < runs {
        tries += 1;
        assert!(tries < 100 * runs, "{name}: too few winning initial states");
        // The domain widened by 10% on each side, so some starts are outside it.
        let x0: Vec<f64> = (0..n)
            .map(|i| {
                let w = dom.hi[i] - dom.lo[i];
                dom.lo[i] - 0.1 * w + rng.next() * 1.2 * w
            })
            .collect();
        // Every third start through swc_init_mode with a random mode.
        let mode0 = (tries % 3 == 0).then(|| (rng.next() * ctl.modes() as f64) as usize);
        let t = simulate(c, ctl, &x0, mode0, steps, Policy::Lazy);
        match mode0 {
            None => input.push_str(&point("I", &x0)),
            Some(p) => input.push_str(&point(&format!("J {p}"), &x0)),
        }
        let what = format!("{name}: start {x0:?} mode {mode0:?}");
        let t = match t {
            Err(e) => {
                let code = match e {
                    StartError::OutsideDomain => {
                        outside += 1;
                        SWC_ERR_OUTSIDE_DOMAIN
                    }
                    StartError::NotWinning => {
                        losing += 1;
                        SWC_ERR_NOT_WINNING
                    }
                    e => panic!("{what}: {e:?}"),
                };
                expect.push(Expect {
                    code,
                    state: None,
                    what,
                });
                continue;
            }
            Ok(t) => t,
        };
        assert_eq!(t.violation, None, "{what}");
        // A reach-avoid run stops at the target; the C controller must say SWC_REACHED there.
        // Reach-and-stay and recurrence runs go on (and arrive).
        let stops = ctl.problem == Problem::ReachAvoid;
        match t.reached {
            Some(k) if !stops => {
                assert!(k <= t.bound.unwrap(), "{what}");
                assert_eq!(t.samples.len(), steps + 1, "{what}");
                arrivals += 1;
            }
            Some(k) => {
                assert!(k <= t.bound.unwrap(), "{what}");
                assert_eq!(t.samples.len(), k + 1, "{what}");
                arrivals += 1;
            }
            None => assert_eq!(t.samples.len(), steps + 1, "{what}"),
        }
        started += 1;
        let s0 = &t.samples[0];
        // The initial mode: the requested one, or the first whose initial state wins.
        let q0 = (0..n).rev().fold(0usize, |acc, i| {
            acc * ctl.shape[i] as usize + ((x0[i] / hs).round() as i64 - ctl.lo[i]) as usize
        });
        let init_mode = mode0.unwrap_or_else(|| {
            (0..ctl.modes())
                .find(|&p| ctl.is_winning(ctl.state_index(q0, p, 0)))
                .unwrap()
        });
        if ctl.dwell_steps.is_some() {
            assert_eq!(init_mode, s0.mode, "{what}");
        }
        expect.push(Expect {
            code: SWC_OK,
            state: Some((init_mode, s0.q.clone(), 0)),
            what: format!("{what}: init"),
        });
        // At one step of every run, bad measurements first: out of the domain, not finite, far
        // from the model. Each is refused and leaves the state as it was.
        let bad_at = 1 + (rng.next() * (t.samples.len().max(2) - 1) as f64) as usize;
        for (k, smp) in t.samples.iter().enumerate() {
            if k == bad_at {
                let mut far = smp.x.clone();
                far[0] = dom.hi[0] + 10.0 * c.epsilon + 1.0;
                input.push_str(&point("S", &far));
                let mut nan = smp.x.clone();
                nan[n - 1] = f64::NAN;
                input.push_str(&point("S", &nan));
                for _ in 0..2 {
                    expect.push(Expect {
                        code: SWC_ERR_OUTSIDE_DOMAIN,
                        state: None,
                        what: format!("{what}: bad measurement at {k}"),
                    });
                }
                // A domain corner far from every successor of the previous symbolic state.
                let prev = &t.samples[k - 1];
                let post: Vec<f64> = c.modes[prev.mode].post(&prev.q);
                let corner: Vec<f64> = (0..n)
                    .map(|i| {
                        if (post[i] - dom.lo[i]).abs() > (post[i] - dom.hi[i]).abs() {
                            dom.lo[i]
                        } else {
                            dom.hi[i]
                        }
                    })
                    .collect();
                let gap = (0..n)
                    .map(|i| (corner[i] - post[i]).powi(2))
                    .sum::<f64>()
                    .sqrt();
                if gap - c.eta > c.epsilon * 1.01 {
                    tracking_tested += 1;
                    input.push_str(&point("S", &corner));
                    expect.push(Expect {
                        code: SWC_ERR_TRACKING,
                        state: None,
                        what: format!("{what}: far measurement at {k}"),
                    });
                }
                // A state never set up.
                input.push_str(&point("Z", &smp.x));
                expect.push(Expect {
                    code: SWC_ERR_STATE,
                    state: None,
                    what: format!("{what}: zeroed state at {k}"),
                });
            }
            input.push_str(&point("S", &smp.x));
            let arrived = stops && t.reached == Some(k);
            expect.push(Expect {
                code: if arrived {
                    SWC_REACHED
                } else {
                    smp.mode as i64
                },
                state: Some((smp.mode, smp.q.clone(), smp.counter)),
                what: format!("{what}: step {k}"),
            });
            compared += 1;
            if arrived {
                // And it keeps saying so, the state unchanged.
                input.push_str(&point("S", &smp.x));
                expect.push(Expect {
                    code: SWC_REACHED,
                    state: Some((smp.mode, smp.q.clone(), smp.counter)),
                    what: format!("{what}: after arrival"),
                });
            }
        }
        switches += t
            .samples
            .windows(2)
            .filter(|w| w[0].mode != w[1].mode)
            .count();
    }
    let got = run(&exe, &input, &dir);
    if let Some(exe) = &aggressive {
        assert!(
            run(exe, &input, &dir) == got,
            "{name}: the aggressive build decides differently"
        );
    }
    assert_eq!(
        got.len(),
        expect.len(),
        "{name}: one output line per command"
    );
    for (g, e) in got.iter().zip(&expect) {
        assert_eq!(g[0], e.code, "{}: return code", e.what);
        if let Some((mode, q, counter)) = &e.state {
            assert_eq!(g.len(), n + 3, "{}", e.what);
            // Without dwell time the struct's mode is the current (= returned) one; with dwell
            // time it is the symbolic state's, which is the mode applied — the sample's mode.
            assert_eq!(g[1], *mode as i64, "{}: mode", e.what);
            let k: Vec<i64> = g[2..2 + n].to_vec();
            assert_eq!(&coords(&k), q, "{}: symbolic state", e.what);
            assert_eq!(g[2 + n], *counter as i64, "{}: counter", e.what);
        } else {
            assert_eq!(g.len(), 1, "{}", e.what);
        }
    }
    eprintln!(
        "{name}: {started} runs, {compared} steps compared, {switches} switches, {arrivals} \
         arrivals; refused starts: {outside} outside, {losing} not winning; {tracking_tested} \
         tracking errors tested"
    );
    assert!(switches > 0, "{name}: no switching at all");
    if ctl.steps.is_some() {
        assert_eq!(arrivals, runs, "{name}: every run with a target arrives");
    }
    assert!(outside > 0, "{name}: no start outside the domain");
    // SWC_KEEP_C=1 keeps the generated files for inspection.
    if std::env::var_os("SWC_KEEP_C").is_none() {
        std::fs::remove_dir_all(&dir).ok();
    } else {
        eprintln!("{name}: kept {}", dir.display());
    }
    compared
}

/// Issue 13: the C controller with the decision trees instead of the table decides as the Rust
/// closed loop fed the controller the trees define, determinized and set-valued, both
/// semantics, with and without dwell time (the full-size boost converter: its table is the one
/// the trees replace).
#[test]
fn c_tree_controller_decides_as_the_rust_closed_loop() {
    if !have_cc() {
        eprintln!("SKIPPED: no C compiler `cc` on PATH; the emitted C controller was not tested");
        return;
    }
    use swc::closed_loop::tree::Leaves::{Keep, One, Sets};
    use swc::syntax::ast::Semantics::{Adversarial, Choice};
    let dwell = common::dwell_coarse();
    let boost = spec("boost.sw");
    let mut total = 0;
    total += compare_with(
        "boost_tree",
        &boost,
        Some(Adversarial),
        Some(One),
        10,
        1000,
        41,
    );
    total += compare_with(
        "boost_tree_sets_choice",
        &boost,
        Some(Choice),
        Some(Sets),
        10,
        1000,
        42,
    );
    total += compare_with(
        "dwell_tree",
        &dwell,
        Some(Adversarial),
        Some(One),
        10,
        1000,
        43,
    );
    total += compare_with(
        "dwell_tree_sets_choice",
        &dwell,
        Some(Choice),
        Some(Sets),
        10,
        1000,
        44,
    );
    total += compare_with(
        "boost_tree_keep",
        &boost,
        Some(Adversarial),
        Some(Keep),
        10,
        1000,
        45,
    );
    total += compare_with(
        "dwell_tree_keep_choice",
        &dwell,
        Some(Choice),
        Some(Keep),
        10,
        1000,
        46,
    );
    assert!(total >= 10_000, "{total} steps compared");
}

#[test]
fn c_controller_decides_as_the_rust_closed_loop() {
    if !have_cc() {
        eprintln!("SKIPPED: no C compiler `cc` on PATH; the emitted C controller was not tested");
        return;
    }
    let dwell = common::dwell_coarse();
    assert!(dwell.contains("precision eta = 1/(10*sqrt(2))"));
    let a = compare("boost_coarse", &spec("boost_coarse.sw"), 10, 1000, 11);
    let b = compare("dwell_coarse", &dwell, 10, 1000, 12);
    assert!(a + b >= 10_000, "{} steps compared", a + b);
}

/// Nonlinear modes (issue 10): the C controller runs the same Taylor integrator (the tape and
/// its recurrences), so its posts and decisions are the Rust closed loop's, for the pendulum
/// (sin) and the tanks (√, per-mode certificates, dwell time), on coarser lattices.
#[test]
fn c_nonlinear_controller_decides_as_the_rust_closed_loop() {
    if !have_cc() {
        eprintln!("SKIPPED: no C compiler `cc` on PATH; the emitted C controller was not tested");
        return;
    }
    let pendulum = spec("pendulum.sw")
        .replace("precision epsilon = 0.15", "precision epsilon = 0.3")
        .replace(
            "domain [-0.6, 0.6] x [-1.5, 1.5]",
            "domain [-0.4, 0.4] x [-1, 1]",
        )
        .replace(
            "avoid  [-0.25, 0.25] x [-0.6, 0.6]",
            "avoid  [-0.05, 0.05] x [-0.2, 0.2]",
        );
    let tanks = spec("tanks.sw")
        .replace(
            "domain [2, 3.5] x [2, 3.5]",
            "domain [2.2, 3.3] x [2.2, 3.3]",
        )
        .replace("dwell 3.2", "dwell 2.4");
    let a = compare("pendulum_coarse", &pendulum, 12, 1000, 31);
    let b = compare("tanks_coarse", &tanks, 12, 1000, 32);
    assert!(a + b >= 10_000, "{} steps compared", a + b);
}

/// Reach-avoid (issue 9): the C controller moves only to successors with fewer steps and says
/// SWC_REACHED in the same period as the Rust closed loop, under both semantics, with and
/// without a dwell time.
#[test]
fn c_reach_avoid_controller_arrives_as_the_rust_closed_loop() {
    if !have_cc() {
        eprintln!("SKIPPED: no C compiler `cc` on PATH; the emitted C controller was not tested");
        return;
    }
    let choice = std::fs::read_to_string(format!(
        "{}/tests/cases/ok/reach_avoid_choice.sw",
        env!("CARGO_MANIFEST_DIR")
    ))
    .unwrap();
    let adversarial = choice.replace("semantics choice", "semantics adversarial");
    let dwell = choice.replace("sampling 0.5", "sampling 0.5\ndwell 1");
    assert!(adversarial != choice && dwell != choice);
    let mut total = 0;
    for (name, text, seed) in [
        ("reach_choice", &choice, 31),
        ("reach_adversarial", &adversarial, 32),
        ("reach_dwell", &dwell, 33),
    ] {
        total += compare(name, text, 30, 1000, seed);
    }
    assert!(total >= 90, "{total} steps compared");
}

/// The text of `tests/cases/ok/NAME.sw`.
fn case(name: &str) -> String {
    std::fs::read_to_string(format!(
        "{}/tests/cases/ok/{name}.sw",
        env!("CARGO_MANIFEST_DIR")
    ))
    .unwrap()
}

/// Reach-and-stay and recurrence (issue 12): the C controller keeps the goal's progress rule
/// (at the goal: stay in it, or any winning successor) and decides as the Rust closed loop,
/// period by period, both semantics, with and without a dwell time.
#[test]
fn c_reach_stay_and_recurrence_controllers_decide_as_the_rust_closed_loop() {
    if !have_cc() {
        eprintln!("SKIPPED: no C compiler `cc` on PATH; the emitted C controller was not tested");
        return;
    }
    let stay = case("reach_stay");
    let recur = case("recurrence");
    let stay_dwell = stay.replace("sampling 0.5", "sampling 0.5\ndwell 1\nsemantics choice");
    let recur_plain = recur
        .replace("dwell 1\n", "")
        .replace("semantics choice", "semantics adversarial");
    // The patrol example on a coarse lattice: visits that need switching, again and again.
    let patrol = spec("patrol.sw").replace(
        "precision eta = 1/(100*sqrt(2))",
        "precision eta = 1/(4*sqrt(2))",
    );
    let patrol_choice = format!("{patrol}\nsemantics choice\n");
    assert!(stay_dwell != stay && recur_plain != recur && patrol != spec("patrol.sw"));
    let mut total = 0;
    for (name, text, seed) in [
        ("stay", &stay, 41),
        ("stay_dwell_choice", &stay_dwell, 42),
        ("recur_dwell_choice", &recur, 43),
        ("recur", &recur_plain, 44),
        ("patrol", &patrol, 45),
        ("patrol_choice", &patrol_choice, 46),
    ] {
        total += compare(name, text, 10, 1000, seed);
    }
    assert!(total >= 60_000, "{total} steps compared");
}

/// Issue 35: the C controller with trees for every objective with a target — its steps from the
/// steps tree — decides as the Rust closed loop fed the controller the trees define, period by
/// period: reach-avoid, reach-and-stay and recurrence, both semantics, with and without a dwell
/// time, determinized and set-valued.
#[test]
fn c_tree_controllers_with_a_target_decide_as_the_rust_closed_loop() {
    if !have_cc() {
        eprintln!("SKIPPED: no C compiler `cc` on PATH; the emitted C controller was not tested");
        return;
    }
    use swc::closed_loop::tree::Leaves::{Keep, One, Sets};
    use swc::syntax::ast::Semantics::{Adversarial, Choice};
    let reach = case("reach_avoid_choice");
    let reach_dwell = reach.replace("sampling 0.5", "sampling 0.5\ndwell 1");
    let stay = case("reach_stay");
    let recur = case("recurrence");
    let patrol = spec("patrol.sw").replace(
        "precision eta = 1/(100*sqrt(2))",
        "precision eta = 1/(4*sqrt(2))",
    );
    assert!(reach_dwell != reach && patrol != spec("patrol.sw"));
    let mut total = 0;
    for (name, text, semantics, leaves, seed) in [
        ("reach_tree_choice", &reach, Choice, One, 51),
        ("reach_tree_adversarial", &reach, Adversarial, Sets, 52),
        ("reach_tree_dwell", &reach_dwell, Choice, Sets, 53),
        ("stay_tree", &stay, Adversarial, One, 54),
        ("stay_tree_choice", &stay, Choice, Sets, 55),
        ("recur_tree", &recur, Choice, One, 43),
        ("patrol_tree", &patrol, Adversarial, Sets, 57),
        ("reach_tree_keep", &reach, Choice, Keep, 58),
        ("patrol_tree_keep", &patrol, Choice, Keep, 59),
    ] {
        total += compare_with(name, text, Some(semantics), Some(leaves), 10, 1000, seed);
    }
    assert!(total >= 20_000, "{total} steps compared");
}

/// The paper's full-size controllers (boost: 642 001 states; dwell: 7 696 008) through the same
/// comparison, fewer runs. Slow (synthesis and compiling a megabyte-sized table).
#[test]
#[ignore = "slow: the full-size controllers; run with --ignored"]
fn full_size_c_controllers_decide_as_the_rust_closed_loop() {
    if !have_cc() {
        eprintln!("SKIPPED: no C compiler `cc` on PATH; the emitted C controller was not tested");
        return;
    }
    compare("boost", &spec("boost.sw"), 4, 1000, 21);
    compare("dwell", &spec("dwell.sw"), 4, 1000, 22);
}

/// The C controller in the loop with a disturbed plant and noisy measurements (issue 30): the
/// dwell example with a disturbance on both modes and a measurement error, compiled strictly,
/// driven line by line — the plant (in the test, piecewise-constant disturbance on 16 pieces a
/// period, random or the worst vertex in the certificate's norm) flows with the mode the C
/// controller returns, which sees only the measured state (the plant plus noise from the error
/// box). At every instant the controller accepts the measurement (no tracking error: it allows
/// ε + ‖z‖) and the plant is within ε of the symbolic state the C code holds.
#[test]
fn c_controller_drives_a_disturbed_plant() {
    use std::io::{BufRead, BufReader, Write as _};
    if !have_cc() {
        eprintln!("no C compiler: skipped");
        return;
    }
    let text = std::fs::read_to_string(format!(
        "{}/tests/cases/ok/dwell_disturbed.sw",
        env!("CARGO_MANIFEST_DIR")
    ))
    .unwrap();
    let s = driver::synthesize(&text, None, u128::MAX, &mut |_| {}).unwrap();
    let (c, ctl) = (&s.certified, &s.controller);
    let (h, src) = swc::emit::c::emit_with(c, ctl, None, "ctrl.h");
    let dir = common::temp_dir("c-disturbed");
    std::fs::write(dir.join("ctrl.h"), &h).unwrap();
    std::fs::write(dir.join("ctrl.c"), &src).unwrap();
    std::fs::write(dir.join("main.c"), MAIN).unwrap();
    let exe = build(&dir, "strict", STRICT).unwrap_or_else(|e| panic!("cc failed:\n{e}"));
    let mut child = Command::new(&exe)
        .stdin(std::process::Stdio::piped())
        .stdout(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let mut to_c = child.stdin.take().unwrap();
    let mut from_c = BufReader::new(child.stdout.take().unwrap());
    let mut ask = |line: String| -> Vec<i64> {
        to_c.write_all(line.as_bytes()).unwrap();
        to_c.flush().unwrap();
        let mut reply = String::new();
        from_c.read_line(&mut reply).unwrap();
        reply
            .split_whitespace()
            .map(|v| v.parse::<i64>().unwrap())
            .collect()
    };
    let n = 2;
    let z = c.system.measurement.as_ref().unwrap().z.clone();
    let dom = c.system.domain.clone();
    let pieces = 16;
    let flows: Vec<_> = c
        .modes
        .iter()
        .map(|m| {
            let (a, b, _) = m.affine().unwrap();
            let (phi, gamma) = swc::numerics::flow::input_flow(a, c.tau_s / pieces as f64);
            (phi, gamma, b.clone())
        })
        .collect();
    let mut rng = Rng(77);
    let (mut runs, mut periods) = (0, 0);
    while runs < 12 {
        let x0: Vec<f64> = (0..n)
            .map(|i| dom.lo[i] + rng.next() * (dom.hi[i] - dom.lo[i]))
            .collect();
        let measure = |x: &[f64], rng: &mut Rng| -> Vec<f64> {
            (0..n)
                .map(|i| x[i] + z[i] * (2.0 * rng.next() - 1.0))
                .collect()
        };
        let r = ask(point("I", &measure(&x0, &mut rng)));
        if r[0] != SWC_OK {
            assert!(
                r[0] == SWC_ERR_NOT_WINNING || r[0] == SWC_ERR_OUTSIDE_DOMAIN,
                "{r:?}"
            );
            continue;
        }
        runs += 1;
        let worst = runs % 2 == 0;
        let mut x = nalgebra::DVector::from_column_slice(&x0);
        for k in 0..200 {
            let r = ask(point("S", &measure(x.as_slice(), &mut rng)));
            assert!(r[0] >= 0, "run {runs}, period {k}: code {}", r[0]);
            let p = r[0] as usize;
            let q: Vec<f64> = r[2..2 + n]
                .iter()
                .map(|&k| k as f64 * ctl.spacing)
                .collect();
            let dist = (0..n).map(|i| (x[i] - q[i]).powi(2)).sum::<f64>().sqrt();
            assert!(
                dist <= c.epsilon * (1.0 + 1e-9),
                "run {runs}, period {k}: ‖x − q‖ = {dist}"
            );
            // The mode swc_step returns is the one to apply during the period that starts now.
            let flow_mode = p;
            let (phi, gamma, b) = &flows[flow_mode];
            let w_box = c.system.modes[flow_mode].disturbance.as_ref().unwrap();
            let m = &c.matrices[flow_mode].m;
            let mut y = nalgebra::DVector::from_column_slice(&q);
            for _ in 0..pieces {
                let g = m * (&x - &y);
                let w = nalgebra::DVector::from_fn(n, |i, _| {
                    if worst {
                        if g[i] >= 0.0 {
                            w_box.hi[i]
                        } else {
                            w_box.lo[i]
                        }
                    } else {
                        w_box.lo[i] + rng.next() * (w_box.hi[i] - w_box.lo[i])
                    }
                });
                x = phi * &x + gamma * (b + &w);
                y = phi * &y + gamma * b;
            }
            periods += 1;
        }
    }
    drop(to_c);
    assert!(child.wait().unwrap().success());
    eprintln!("C controller with a disturbed plant: {runs} runs, {periods} periods");
}
