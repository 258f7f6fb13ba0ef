//! The abstraction on cells (issue 31): every transition of a coarse vehicle maze against an
//! independent integrator of the dynamics written here in Rust (not the spec's lowering),
//! closed loops from random winning starts that reach the target and never touch a wall, an
//! affine spec's transitions the same way, ctrl.bin version 3 round trip, and the CLI.

use crate::common::{Rng, swc, temp_dir};
use swc::driver;
use swc::numerics::ode;

/// SCOTS's vehicle on a small grid: 15 × 15 × 16 cells, 15 inputs, one wall.
const VEHICLE: &str = "
system coarse_vehicle
state x, y, theta
input v in [-0.9, 0.9] step 0.9
input w in [-0.9, 0.9] step 0.45
mode u(v, w) {
  der x = v * cos(atan(tan(w) / 2) + theta) / cos(atan(tan(w) / 2))
  der y = v * sin(atan(tan(w) / 2) + theta) / cos(atan(tan(w) / 2))
  der theta = v * tan(w)
}
sampling 0.3
precision cells = [0.2, 0.2, 0.2]
domain [0, 3] x [0, 3] x [-1.6, 1.6]
avoid [1.2, 1.4] x [0, 2] x [-1.6, 1.6]
reach [2.4, 3] x [0, 0.6] x [-1.6, 1.6]
";

/// Synthesis on cells with a 1 GiB budget, no progress, no artifacts.
fn synth(spec: &str) -> driver::CoverSynthesis {
    driver::synthesize_cover(spec, 1 << 30, 0, &mut |_| {}, &Default::default()).unwrap()
}

/// The closed loop without disturbance or noise.
const NOMINAL: swc::closed_loop::cells::Perturb = swc::closed_loop::cells::Perturb {
    disturbance: swc::closed_loop::cells::CellDisturbance::Zero,
    noise: false,
    seed: 1,
};

/// The vehicle's field for input (v, w), written independently of the spec.
fn vehicle(v: f64, w: f64) -> impl FnMut(&[f64], &mut [f64]) {
    let a = (w.tan() / 2.0).atan();
    move |x: &[f64], out: &mut [f64]| {
        out[0] = v * (a + x[2]).cos() / a.cos();
        out[1] = v * (a + x[2]).sin() / a.cos();
        out[2] = v * w.tan();
    }
}

/// The inputs of mode p, in the spec's order (first input slowest).
fn inputs(p: usize) -> (f64, f64) {
    let v = [-0.9, 0.0, 0.9];
    let w = [-0.9, -0.45, 0.0, 0.45, 0.9];
    (v[p / 5], w[p % 5])
}

fn point_in(g: &swc::lattice::CellGrid, k: &[i64], rng: &mut Rng) -> Vec<f64> {
    (0..k.len())
        .map(|i| g.origin[i] + (k[i] as f64 + rng.next()) * g.widths[i])
        .collect()
}

#[test]
fn every_sampled_post_of_the_vehicle_lies_in_a_successor_cell() {
    let c = driver::check_cover(VEHICLE).unwrap();
    assert_eq!(c.cells, 3600);
    assert_eq!(c.system.modes.len(), 15);
    assert_eq!(c.system.modes[2].name, "u[v=-0.9,w=0]");
    let a = swc::abstraction::cover::build_cover(&c, &Default::default());
    let mut rng = Rng(7);
    let (mut checked, mut empty) = (0, 0);
    let mut ws = Default::default();
    for q in (0..a.points() as u32).step_by(3) {
        let k = a.indices(q);
        let centre: Vec<f64> = (0..3).map(|i| c.grid.centre(i, k[i])).collect();
        for p in 0..a.modes() {
            let row = a.post(q, p);
            let (v, w) = inputs(p);
            let mut f = vehicle(v, w);
            let mut post = vec![0.0; 3];
            c.modes[p].post.apply_into(&centre, &mut post, &mut ws);
            for _ in 0..4 {
                let x = point_in(&c.grid, &k, &mut rng);
                let (y, _) = ode::integrate(&mut f, &x, 0.3, 1e-12).unwrap();
                // The enclosure itself, for every row (also those stored empty).
                for i in 0..3 {
                    assert!(
                        (y[i] - post[i]).abs() <= c.modes[p].radius[i],
                        "cell {k:?} mode {p}: {x:?} → {y:?} is outside {post:?} ± {:?}",
                        c.modes[p].radius
                    );
                }
                if row.is_empty() {
                    empty += 1;
                    continue;
                }
                let cell = c.grid.cell_of(&y).unwrap_or_else(|| {
                    panic!("cell {k:?} mode {p}: {x:?} → {y:?} leaves the domain")
                });
                let flat = cell[0] + 15 * (cell[1] + 15 * cell[2]);
                assert!(
                    row.contains(&(flat as u32)),
                    "cell {k:?} mode {p}: {x:?} → {y:?} in cell {cell:?}, not among {row:?}"
                );
                checked += 1;
            }
        }
    }
    // Most rows stay in the domain; the ones that leave it are refused, not checked.
    assert!(checked > 30_000 && empty > 0, "{checked} {empty}");
}

#[test]
fn closed_loops_of_the_vehicle_reach_the_target_and_never_touch_the_wall() {
    let s = synth(VEHICLE);
    let ctl = &s.controller;
    let g = ctl.cells.as_ref().unwrap();
    let steps = ctl.steps.as_ref().unwrap();
    let winning: Vec<usize> = (0..ctl.states())
        .filter(|&q| ctl.is_winning(q) && steps[q] > 0)
        .collect();
    assert!(winning.len() > 100, "{}", winning.len());
    let mut rng = Rng(11);
    for run in 0..60 {
        let q0 = winning[(rng.next() * winning.len() as f64) as usize];
        let mut x = point_in(g, &ctl.indices(q0), &mut rng);
        let bound = steps[q0];
        let mut arrived = None;
        for t in 0..=bound {
            let k = g
                .cell_of(&x)
                .unwrap_or_else(|| panic!("run {run}: {x:?} left the domain"));
            assert!(
                !(1.2..=1.4).contains(&x[0]) || x[1] > 2.0,
                "run {run}: {x:?} is in the wall at period {t}"
            );
            if (2.4..=3.0).contains(&x[0]) && (0.0..=0.6).contains(&x[1]) {
                arrived = Some(t);
                break;
            }
            let q = ctl.flat_index(&k).unwrap();
            assert!(
                ctl.is_winning(q),
                "run {run}: {x:?} in a losing cell at period {t}"
            );
            let p = (0..ctl.modes()).find(|&p| ctl.is_allowed(q, p)).unwrap();
            let (v, w) = inputs(p);
            x = ode::integrate(&mut vehicle(v, w), &x, 0.3, 1e-12)
                .unwrap()
                .0;
        }
        assert!(
            arrived.is_some(),
            "run {run}: not at the target within {bound} periods"
        );
    }
}

#[test]
fn an_unstable_affine_systems_transitions_hold_every_sampled_post() {
    // The double integrator: no certificate exists; the exact flow's enclosure is |Φ|·w/2.
    let spec = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/cases/ok/cells_double_integrator.sw"
    ))
    .unwrap();
    let c = driver::check_cover(&spec).unwrap();
    let a = swc::abstraction::cover::build_cover(&c, &Default::default());
    let forces = [-1.0, -0.5, 0.0, 0.5, 1.0];
    let mut rng = Rng(3);
    let mut checked = 0;
    for q in (0..a.points() as u32).step_by(7) {
        let k = a.indices(q);
        for (p, &f) in forces.iter().enumerate() {
            let row = a.post(q, p);
            if row.is_empty() {
                continue;
            }
            for _ in 0..4 {
                let x = point_in(&c.grid, &k, &mut rng);
                // Exact: p + v τ + f τ²/2, v + f τ.
                let tau = 0.2;
                let y = [x[0] + x[1] * tau + f * tau * tau / 2.0, x[1] + f * tau];
                let cell = c.grid.cell_of(&y).unwrap();
                let flat = (cell[0] + 40 * cell[1]) as u32;
                assert!(
                    row.contains(&flat),
                    "{k:?} {p}: {y:?} in {cell:?}, not in {row:?}"
                );
                checked += 1;
            }
        }
    }
    assert!(checked > 1_000, "{checked}");
    // A safety game on it keeps a band of states around v = 0 (slow enough to brake).
    let s = synth(&spec);
    let w = s.controller.winning_states();
    assert!(w > 200 && w < 1600, "{w}");
}

#[test]
fn ctrl_bin_version_3_round_trips_and_tampering_is_caught() {
    let s = synth(VEHICLE);
    let bytes = swc::emit::bin::encode(&s.controller);
    assert_eq!(u32::from_le_bytes(bytes[8..12].try_into().unwrap()), 3);
    let back = swc::emit::bin::decode(&bytes).unwrap();
    assert_eq!(back.cells, s.controller.cells);
    assert_eq!(back.allowed, s.controller.allowed);
    assert_eq!(back.steps, s.controller.steps);
    assert_eq!(back.mode_names, s.controller.mode_names);
    let mut bad = bytes.clone();
    let at = bad.len() / 2;
    bad[at] ^= 1;
    assert!(swc::emit::bin::decode(&bad).is_err());
}

#[test]
fn the_cli_checks_synthesises_simulates_verifies_and_plots_on_cells() {
    let dir = temp_dir("cells_cli");
    let spec = dir.join("vehicle.sw");
    std::fs::write(&spec, VEHICLE).unwrap();
    let spec = spec.to_str().unwrap();
    let (code, out, _) = swc(&["check", spec]);
    assert_eq!(code, 0);
    assert!(
        out.contains("no certificate: the abstraction on cells"),
        "{out}"
    );
    assert!(out.contains("3600 (15 × 15 × 16"), "{out}");
    let bin = dir.join("ctrl.bin");
    let csv = dir.join("ctrl.csv");
    let (code, out, err) = swc(&[
        "synth",
        spec,
        "-o",
        bin.to_str().unwrap(),
        "-o",
        csv.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("abstraction on cells"), "{out}");
    let text = std::fs::read_to_string(&csv).unwrap();
    assert!(text.starts_with("x,y,theta,allowed,steps\n"), "{text}");
    let (code, out, _) = swc(&["info", bin.to_str().unwrap()]);
    assert_eq!(code, 0);
    assert!(
        out.contains("format version 3") && out.contains("widths [0.2, 0.2, 0.2]"),
        "{out}"
    );
    // The decision trees: JSON (read back by info, simulate and verify), DOT and C.
    let t = dir.join("ctrl.tree.json");
    let (tdot, tc) = (dir.join("ctrl.tree.dot"), dir.join("ctrl.tree.c"));
    let (code, _, err) = swc(&[
        "synth",
        spec,
        "-o",
        t.to_str().unwrap(),
        "-o",
        tdot.to_str().unwrap(),
        "-o",
        tc.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    let json = std::fs::read_to_string(&t).unwrap();
    assert!(
        json.contains("\"version\": 2")
            && json.contains("\"lt_value\"")
            && !json.contains("\"eta\""),
        "{json}"
    );
    let dot = std::fs::read_to_string(&tdot).unwrap();
    assert!(dot.contains("(cell ≤ "), "{dot}");
    assert!(
        std::fs::read_to_string(&tc)
            .unwrap()
            .contains("swc_tree_leaf")
    );
    assert!(dir.join("ctrl.tree.h").exists());
    let (code, out, _) = swc(&["info", t.to_str().unwrap()]);
    assert_eq!(code, 0);
    assert!(
        out.contains("format swc-tree version 2") && out.contains("widths [0.2, 0.2, 0.2]"),
        "{out}"
    );
    // Not on cells: the JSON table, DOT of the transitions; choice semantics. SCOTS where the
    // cells' centres are on its grid only (here 0.1, 0.3, …: refused before the work).
    for f in ["ctrl.json", "ctrl.dot"] {
        let (code, _, err) = swc(&["synth", spec, "-o", dir.join(f).to_str().unwrap()]);
        assert_eq!(code, 1, "{f}");
        assert!(err.contains("does not take controllers on cells"), "{err}");
    }
    let (code, _, err) = swc(&["synth", spec, "-o", dir.join("ctrl.scs").to_str().unwrap()]);
    assert_eq!(code, 1);
    assert!(err.contains("shift its domain by"), "{err}");
    assert!(!dir.join("ctrl.scs").exists());
    let (code, _, err) = swc(&[
        "synth",
        spec,
        "--semantics",
        "choice",
        "-o",
        bin.to_str().unwrap(),
    ]);
    assert_eq!(code, 2, "{err}");
    // simulate and verify on cells, from the centre of a winning cell the CSV lists (one not
    // in the target).
    let row = text
        .lines()
        .skip(1)
        .find(|l| !l.ends_with(",0"))
        .unwrap()
        .split(',')
        .take(3)
        .collect::<Vec<_>>()
        .join(",");
    let b = bin.to_str().unwrap();
    let (code, out, err) = swc(&["simulate", spec, b, "--from", &row]);
    assert_eq!(code, 0, "{out}{err}");
    assert!(out.contains("every guarantee held"), "{out}");
    let (code, out, err) = swc(&["verify", spec, b]);
    assert_eq!(code, 0, "{out}{err}");
    assert!(out.contains("holds for"), "{out}");
    // The tree file in the loop: the same commands.
    let tj = t.to_str().unwrap();
    let traj = dir.join("traj.csv");
    let (code, out, err) = swc(&[
        "simulate",
        spec,
        tj,
        "--from",
        &row,
        "-o",
        traj.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{out}{err}");
    assert!(out.contains("every guarantee held"), "{out}");
    let (code, out, err) = swc(&["verify", spec, tj]);
    assert_eq!(code, 0, "{out}{err}");
    assert!(out.contains("holds for"), "{out}");
    // The trajectory in the lattice's columns (q_…: the measured cell's centre).
    let csv = std::fs::read_to_string(&traj).unwrap();
    assert!(
        csv.starts_with("t,x,y,theta,q_x,q_y,q_theta,mode,counter,distance,sample\n"),
        "{csv}"
    );
    // A losing start is refused.
    let (code, _, err) = swc(&["simulate", spec, b, "--from", "1.3,1,0"]);
    assert_eq!(code, 1);
    assert!(err.contains("not in a winning cell"), "{err}");
    // The map of a controller on cells: a slice through θ with the spec's boxes.
    let png = dir.join("map.png");
    let (code, _, err) = swc(&[
        "plot",
        b,
        "-o",
        png.to_str().unwrap(),
        "--spec",
        spec,
        "--at",
        "theta=0.1",
        "--trajectory",
        traj.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    let bytes = std::fs::read(&png).unwrap();
    assert!(bytes.starts_with(b"\x89PNG") && bytes.len() > 10_000);
}

/// The C driver for a controller on cells: `I x…` swc_init, `S x…` swc_step; prints the code.
const C_MAIN: &str = r#"#include <stdio.h>
#include <string.h>
#include "ctrl.h"
int main(void)
{
    struct swc_state s;
    char cmd[4];
    double x[SWC_DIM];
    int j, r;
    memset(&s, 0, sizeof s);
    memset(x, 0, sizeof x);
    if (swc_step(&s, x, NULL) != SWC_ERR_STATE || swc_init(NULL, x) != SWC_ERR_ARGUMENT) {
        return 3;
    }
    while (scanf("%3s", cmd) == 1) {
        for (j = 0; j < SWC_DIM; j++) {
            if (scanf("%lf", &x[j]) != 1) {
                return 2;
            }
        }
        r = cmd[0] == 'I' ? swc_init(&s, x) : swc_step(&s, x, NULL);
        printf("%d\n", r);
    }
    return 0;
}
"#;

/// Compiles the C controller on cells of `ctl` (with `trees` in place of the table when given)
/// and drives it with the samples of `runs` closed loops of the Rust `simulate` from random
/// winning cells (at most `periods` each): every decision (mode, SWC_REACHED) must be the
/// same. Then each `(x, code)` of `extra` (outside the domain, a losing cell).
fn c_decides_as_rust(
    name: &str,
    covered: &swc::certify::cover::Covered,
    ctl: &swc::closed_loop::controller::Controller,
    trees: Option<&swc::closed_loop::tree::Trees>,
    runs: usize,
    periods: usize,
    extra: &[(Vec<f64>, i64)],
) {
    if std::process::Command::new("cc")
        .arg("--version")
        .output()
        .is_err()
    {
        eprintln!("no C compiler: skipped");
        return;
    }
    let dir = temp_dir(name);
    let (h, c) = swc::emit::c::emit_cells(ctl, trees, "ctrl.h");
    // The closed loop runs the controller the trees define.
    let ctl = &match trees {
        Some(t) => t.controller(ctl.clone()),
        None => ctl.clone(),
    };
    std::fs::write(dir.join("ctrl.h"), h).unwrap();
    std::fs::write(dir.join("ctrl.c"), c).unwrap();
    std::fs::write(dir.join("main.c"), C_MAIN).unwrap();
    let exe = dir.join("drive");
    let out = std::process::Command::new("cc")
        .args([
            "-std=c99",
            "-Wall",
            "-Wextra",
            "-Werror",
            "-pedantic",
            "-O2",
            "-o",
        ])
        .arg(&exe)
        .arg(dir.join("main.c"))
        .arg(dir.join("ctrl.c"))
        .arg("-lm")
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let g = ctl.cells.as_ref().unwrap();
    let mut rng = Rng(5);
    let mut input = String::new();
    let mut expected = Vec::new();
    let line = |cmd: &str, x: &[f64]| {
        let xs: Vec<String> = x.iter().map(|v| format!("{v:.17e}")).collect();
        format!("{cmd} {}\n", xs.join(" "))
    };
    // Cells where a run can start (with a dwell time: (cell, p, 0) winning for some p), not
    // at a reach-avoid goal.
    let starts: Vec<usize> = (0..ctl.points())
        .filter(|&q| {
            (0..ctl.modes()).any(|p| {
                let s = ctl.state_index(q, p, 0);
                ctl.is_winning(s) && ctl.steps.as_ref().is_none_or(|st| st[s] > 0)
            })
        })
        .collect();
    assert!(!starts.is_empty());
    let mut decisions = 0;
    for _ in 0..runs {
        let q0 = starts[(rng.next() * starts.len() as f64) as usize];
        let x0 = point_in(g, &ctl.indices(q0), &mut rng);
        let run = swc::closed_loop::cells::simulate(covered, ctl, &x0, periods, true, NOMINAL);
        assert!(run.violation.is_none(), "{:?}", run.violation);
        input.push_str(&line("I", &run.samples[0]));
        expected.push(0);
        for (t, x) in run.samples.iter().enumerate() {
            let code = match run.modes.get(t) {
                Some(&p) => p as i64,
                None if run.arrived == Some(t) => -8, // SWC_REACHED at the arrival
                None => break,                        // the run's last sample
            };
            input.push_str(&line("S", x));
            expected.push(code);
            decisions += 1;
        }
    }
    assert!(decisions > runs, "{decisions} decisions");
    for (x, code) in extra {
        input.push_str(&line("S", x));
        expected.push(*code);
    }
    std::fs::write(dir.join("input.txt"), &input).unwrap();
    let out = std::process::Command::new(&exe)
        .stdin(std::fs::File::open(dir.join("input.txt")).unwrap())
        .output()
        .unwrap();
    assert!(out.status.success(), "{:?}", out.status);
    let got: Vec<i64> = String::from_utf8(out.stdout)
        .unwrap()
        .lines()
        .map(|l| l.parse().unwrap())
        .collect();
    assert_eq!(got.len(), expected.len());
    for (i, (a, b)) in got.iter().zip(&expected).enumerate() {
        assert_eq!(a, b, "command {i}");
    }
}

#[test]
fn the_c_controller_on_cells_decides_as_the_rust_closed_loop() {
    let s = synth(VEHICLE);
    // Outside the domain and in the wall (a losing cell).
    let extra = [(vec![-1.0, 0.5, 0.0], -3), (vec![1.3, 1.0, 0.0], -4)];
    c_decides_as_rust(
        "cells_c",
        &s.covered,
        &s.controller,
        None,
        20,
        10_000,
        &extra,
    );
    // The decision trees in place of the table (one mode per leaf, and `keep`).
    for (leaves, name) in [
        (swc::closed_loop::tree::Leaves::One, "cells_tree_one"),
        (swc::closed_loop::tree::Leaves::Keep, "cells_tree_keep"),
    ] {
        let t = swc::closed_loop::tree::build(&s.controller, leaves).unwrap();
        c_decides_as_rust(
            name,
            &s.covered,
            &s.controller,
            Some(&t),
            20,
            10_000,
            &extra,
        );
    }
}

/// With a dwell time (the double integrator, N = 2, safety and reach-avoid): the C controller
/// carries the mode and the counter as the Rust loop does, with the table and with trees, and
/// every Rust run keeps the dwell time (`simulate` checks each switch).
#[test]
fn the_c_controller_on_cells_with_a_dwell_time_decides_as_the_rust_closed_loop() {
    let di = include_str!("../cases/ok/cells_double_integrator.sw");
    for (spec, name) in [
        (
            format!("{di}\ndwell 0.4\nsafe [-0.9, 0.9] x [-0.9, 0.9]"),
            "cells_dwell_safety",
        ),
        (
            format!("{di}\ndwell 0.6\nreach [0.2, 0.5] x [-0.2, 0.2]"),
            "cells_dwell_reach",
        ),
    ] {
        let s = synth(&spec);
        assert!(s.controller.dwell_steps.unwrap() >= 2);
        let extra = [(vec![1.5, 0.0], -3)];
        c_decides_as_rust(name, &s.covered, &s.controller, None, 30, 200, &extra);
        for leaves in [
            swc::closed_loop::tree::Leaves::One,
            swc::closed_loop::tree::Leaves::Sets,
        ] {
            let t = swc::closed_loop::tree::build(&s.controller, leaves).unwrap();
            c_decides_as_rust(
                &format!("{name}_{leaves:?}"),
                &s.covered,
                &s.controller,
                Some(&t),
                30,
                200,
                &extra,
            );
        }
        // verify holds, and catches a controller that allows a switch before the dwell time.
        let meter = Default::default();
        assert!(swc::closed_loop::cells::verify(&s.covered, &s.controller, 1, 1, &meter).is_ok());
        let mut early = s.controller.clone();
        let at = (0..early.points())
            .map(|q| early.state_index(q, 0, 0))
            .find(|&st| early.is_winning(st) && early.steps.as_ref().is_none_or(|k| k[st] > 0))
            .unwrap();
        early.allowed.insert(at, 1);
        let e = swc::closed_loop::cells::verify(&s.covered, &early, 1, 1, &meter).unwrap_err();
        assert!(e.why.contains("before the dwell time"), "{e:?}");
        // Under a random disturbance and noise too, a run never switches before the dwell time.
        let g = s.controller.cells.as_ref().unwrap();
        let mut rng = Rng(9);
        for q in (0..s.controller.points()).step_by(7) {
            if !(0..s.controller.modes())
                .any(|p| s.controller.is_winning(s.controller.state_index(q, p, 0)))
            {
                continue;
            }
            let x0 = point_in(g, &s.controller.indices(q), &mut rng);
            let run = swc::closed_loop::cells::simulate(
                &s.covered,
                &s.controller,
                &x0,
                100,
                true,
                swc::closed_loop::cells::Perturb {
                    disturbance: swc::closed_loop::cells::CellDisturbance::Random,
                    noise: true,
                    seed: q as u64,
                },
            );
            assert!(run.violation.is_none(), "from {x0:?}: {:?}", run.violation);
        }
    }
}

#[allow(clippy::approx_constant)] // τ = 3.14159 is the spec's, deliberately not π
/// A time-varying disturbance that changes sign within a period (review of issue 31: the
/// constant-w bound |Γ|·w̄ would be too small here): the oscillator over half a turn, w
/// bang-bang with the sign of the flow's entry, from random points of random cells. Every post
/// lies in the proven box about the centre's post, and in a cell of the row.
#[test]
fn a_bang_bang_disturbance_and_a_measurement_error_stay_inside_the_enclosure() {
    let spec = "
state x, y
mode spin { der x = y; der y = -x }
disturbance [-0.01, 0.01] x [0, 0]
measurement error [0.004, 0.004]
sampling 3.14159
precision cells = [0.1, 0.1]
domain [-2, 2] x [-2, 2]
";
    let c = driver::check_cover(spec).unwrap();
    let a = swc::abstraction::cover::build_cover(&c, &Default::default());
    let r = &c.modes[0].radius;
    let tau = 3.14159;
    let mut rng = Rng(9);
    let mut worst: f64 = 0.0;
    for q in (0..a.points() as u32).step_by(5) {
        let k = a.indices(q);
        let centre: Vec<f64> = (0..2).map(|i| c.grid.centre(i, k[i])).collect();
        let post_c = [-centre[0], -centre[1]]; // Φ = −I at τ ≈ π (to 3·10⁻⁶)
        for _ in 0..3 {
            // A start within z of the cell, and the worst w for the x axis: w_x = w̄·sign of
            // the (x, x) entry of e^{A(τ − s)} = cos(τ − s).
            let mut x: Vec<f64> = point_in(&c.grid, &k, &mut rng);
            for xi in x.iter_mut() {
                *xi += (rng.next() * 2.0 - 1.0) * 0.004;
            }
            let steps = 20_000;
            let h = tau / steps as f64;
            for s in 0..steps {
                let t = (s as f64 + 0.5) * h;
                let w = 0.01 * (tau - t).cos().signum();
                // One RK4 step of ẋ = y + w, ẏ = −x (w constant over the step).
                let f = |p: [f64; 2]| [p[1] + w, -p[0]];
                let p = [x[0], x[1]];
                let k1 = f(p);
                let k2 = f([p[0] + h / 2.0 * k1[0], p[1] + h / 2.0 * k1[1]]);
                let k3 = f([p[0] + h / 2.0 * k2[0], p[1] + h / 2.0 * k2[1]]);
                let k4 = f([p[0] + h * k3[0], p[1] + h * k3[1]]);
                for i in 0..2 {
                    x[i] = p[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
                }
            }
            for i in 0..2 {
                let d = (x[i] - post_c[i]).abs();
                worst = worst.max(d / r[i]);
                assert!(
                    d <= r[i],
                    "{k:?}: {x:?} is {d} from the centre's post, radius {}",
                    r[i]
                );
            }
            let row = a.post(q, 0);
            if !row.is_empty() {
                // Measured within z of the post: every such cell is in the row.
                for dx in [-0.004, 0.004] {
                    for dy in [-0.004, 0.004] {
                        if let Some(cell) = c.grid.cell_of(&[x[0] + dx, x[1] + dy]) {
                            let flat = (cell[0] + 40 * cell[1]) as u32;
                            assert!(row.contains(&flat), "{k:?}: {cell:?} not in {row:?}");
                        }
                    }
                }
            }
        }
    }
    // The bound is tight to a few per cent for this w (not vacuous).
    assert!(worst > 0.85, "{worst}");
}

/// The compact tables (rows as boxes, coded predecessor lists) hold exactly the lists' rows and
/// their transposes, and the games on both give the same controller: the vehicle (reach-avoid),
/// the double integrator (safety), with a dwell time, and as reach-and-stay and recurrence.
#[test]
fn compact_tables_equal_the_lists_and_give_the_same_controllers() {
    use swc::abstraction::Transitions;
    use swc::abstraction::cover::{CoverBuf, build_cover, build_cover_tables};
    let di = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/cases/ok/cells_double_integrator.sw"
    ))
    .unwrap();
    let specs = [
        VEHICLE.to_string(),
        di.clone(),
        format!("{di}\ndwell 0.4\nsafe [-0.9, 0.9] x [-0.9, 0.9]"),
        format!("{di}\nstay [-0.3, 0.3] x [-0.3, 0.3]"),
        format!("{di}\nrecur [0.2, 0.5] x [-0.2, 0.2]"),
        format!("{di}\ndwell 0.4\nreach [0.2, 0.5] x [-0.2, 0.2]"),
        // Rows of hundreds of cells (a wide reach set on fine cells): kept, not dropped.
        "state x\nmode a { der x = -x }\nmode b { der x = -x + 0.5 }\ndisturbance [-0.2, 0.2]\nsampling 1\nprecision cells = [0.001]\ndomain [-1, 1]\nsafe [-0.9, 0.9]".to_string(),
        "state x\nmode a { der x = -x }\nmode b { der x = -x + 0.5 }\ndisturbance [-0.2, 0.2]\nsampling 1\nprecision cells = [0.001]\ndomain [-1, 1]\nstay [-0.2, 0.7]".to_string(),
    ];
    for spec in &specs {
        let c = driver::check_cover(spec).unwrap();
        let meter = Default::default();
        let lists = build_cover(&c, &meter);
        let tables = build_cover_tables(&c, &meter).unwrap();
        assert_eq!(tables.points(), lists.points());
        let mut buf = CoverBuf::default();
        let mut total = 0;
        for p in 0..lists.modes() {
            let preds = lists.posts[p].transpose(lists.points());
            for q in 0..lists.points() as u32 {
                assert_eq!(
                    tables.post(q, p, &mut buf),
                    lists.post(q, p),
                    "row ({q}, {p})"
                );
                total += lists.post(q, p).len();
                assert_eq!(
                    tables.pre(q, p, &mut buf),
                    preds.row(q as usize),
                    "pre ({q}, {p})"
                );
            }
        }
        assert_eq!(tables.transitions() as usize, total);
        let a = swc::synthesis::solve_cover(&c, &lists, 7);
        let b = swc::synthesis::solve_cover_tables(&c, &tables, 7, &meter);
        assert_eq!(a, b, "{spec}");
        assert!(a.winning_states() > 0, "{spec}");
    }
}

/// Closed loops on cells under their disturbance (issue 30 item 5 at a small size): the double
/// integrator pushed by a force disturbance and measured with an error, a reach-avoid target;
/// from random winning starts, under random and bang-bang (worst) disturbances and noise, every
/// guarantee holds and the target is reached in time. The same controller under 100 times the
/// disturbance it was built for breaks a guarantee (the check can fail).
#[test]
fn closed_loops_on_cells_hold_under_random_and_worst_disturbances() {
    use swc::closed_loop::cells::{CellDisturbance, Perturb, simulate};
    let base = "
state p, v
input f in [-1, 1] step 0.5
mode push(f) {
  der p = v
  der v = f
}
measurement error [0.002, 0.002]
sampling 0.2
precision cells = [0.05, 0.05]
domain [-1, 1] x [-1, 1]
avoid [-0.2, 0.2] x [0.3, 1]
reach [0.4, 0.8] x [-0.3, 0.3]
";
    let spec = format!("{base}disturbance [0, 0] x [-0.02, 0.02]\n");
    let s = synth(&spec);
    let ctl = &s.controller;
    let g = ctl.cells.as_ref().unwrap();
    let steps = ctl.steps.as_ref().unwrap();
    let winning: Vec<usize> = (0..ctl.states())
        .filter(|&q| ctl.is_winning(q) && steps[q] > 0)
        .collect();
    assert!(winning.len() > 100, "{}", winning.len());
    let mut rng = Rng(21);
    let mut runs = 0;
    for kind in [CellDisturbance::Random, CellDisturbance::Worst] {
        for seed in 0..40 {
            let q0 = winning[(rng.next() * winning.len() as f64) as usize];
            let x0 = point_in(g, &ctl.indices(q0), &mut rng);
            let perturb = Perturb {
                disturbance: kind,
                noise: true,
                seed,
            };
            let run = simulate(&s.covered, ctl, &x0, 1000, true, perturb);
            assert!(
                run.violation.is_none(),
                "{kind:?} from {x0:?}: {:?}",
                run.violation
            );
            assert!(run.arrived.is_some_and(|t| t as u32 <= steps[q0]));
            runs += 1;
        }
    }
    assert_eq!(runs, 80);
    // 100 times the disturbance (stronger than the force): some run breaks a guarantee.
    let big = driver::check_cover(&format!("{base}disturbance [0, 0] x [-2, 2]\n")).unwrap();
    let broken = (0..40).any(|seed| {
        let q0 = winning[(seed * 7919) % winning.len()];
        let x0: Vec<f64> = (0..2).map(|i| g.centre(i, ctl.indices(q0)[i])).collect();
        let perturb = Perturb {
            disturbance: CellDisturbance::Worst,
            noise: false,
            seed: seed as u64,
        };
        simulate(&big, ctl, &x0, 1000, true, perturb)
            .violation
            .is_some()
    });
    assert!(broken, "100 times the disturbance broke nothing");
}

/// The tree file of a controller on cells (version 2) reads back as the trees and the
/// controller they define, cells included; a tampered `cells` object is refused.
#[test]
fn tree_files_on_cells_round_trip_and_bad_cells_are_refused() {
    let s = synth(VEHICLE);
    let ctl = &s.controller;
    for leaves in [
        swc::closed_loop::tree::Leaves::One,
        swc::closed_loop::tree::Leaves::Sets,
        swc::closed_loop::tree::Leaves::Keep,
    ] {
        let t = swc::closed_loop::tree::build(ctl, leaves).unwrap();
        let mut bytes = Vec::new();
        swc::emit::tree::write_json(ctl, &t, &mut bytes).unwrap();
        let (back, trees) = swc::emit::tree::decode(&bytes, 1 << 30).unwrap();
        assert_eq!(trees, t);
        assert_eq!(back, t.controller(ctl.clone()));
        assert_eq!(back.cells, ctl.cells);
        // Every winning cell keeps its steps, and each allowed mode is allowed by the table.
        for q in 0..ctl.states() {
            assert_eq!(back.is_winning(q), ctl.is_winning(q));
            for p in (0..ctl.modes()).filter(|&p| back.is_allowed(q, p)) {
                assert!(ctl.is_allowed(q, p));
            }
        }
    }
    let t = swc::closed_loop::tree::build(ctl, swc::closed_loop::tree::Leaves::One).unwrap();
    let mut bytes = Vec::new();
    swc::emit::tree::write_json(ctl, &t, &mut bytes).unwrap();
    let good: serde_json::Value = serde_json::from_slice(&bytes).unwrap();
    type Corrupt = Box<dyn Fn(&mut serde_json::Value)>;
    let cases: Vec<Corrupt> = vec![
        Box::new(|v| v["cells"]["widths"][1] = (-0.2).into()),
        Box::new(|v| v["cells"]["widths"][1] = 0.0.into()),
        Box::new(|v| v["cells"]["origin"] = serde_json::json!([0.0, 0.0])),
        Box::new(|v| v["cells"]["counts"][0] = 0.into()),
        Box::new(|v| v["cells"]["origin"][0] = "x".into()),
        Box::new(|v| v["cells"]["counts"][2] = "35".into()),
    ];
    for (i, corrupt) in cases.iter().enumerate() {
        let mut v = good.clone();
        corrupt(&mut v);
        let bytes = serde_json::to_vec(&v).unwrap();
        match swc::emit::tree::decode(&bytes, 1 << 30) {
            Ok(_) => panic!("case {i}: accepted a tree file with bad cells"),
            Err(e) => assert!(e.contains("cells"), "case {i}: {e}"),
        }
    }
}

/// `guarantee plant` on cells: an action is refused exactly where its trajectories may leave
/// the boxes between samples. On the coarse maze every action the proven tube keeps is checked
/// by integrating the vehicle (its field written here) from 9 points of the cell (its centre and
/// its 8 corners) at 16 points of the period: none
/// may touch the wall or leave the domain (soundness); and the tube refuses few actions whose
/// sampled trajectories stay clear (tightness). Then the controller: no larger than the one for
/// the sampling instants only, and its closed loops keep the boxes at 16 points a period.
#[test]
fn guarantee_plant_on_cells_refuses_what_may_leave_the_boxes_between_samples() {
    let spec = format!("{VEHICLE}guarantee plant\n");
    let c = driver::check_cover(&spec).unwrap();
    let b = c.between.as_ref().expect("guarantee plant");
    let g = &c.grid;
    let sys = &c.system;
    let ok = |x: &[f64]| {
        (0..3).all(|i| sys.domain.lo[i] <= x[i] && x[i] <= sys.domain.hi[i])
            && !sys
                .avoid
                .iter()
                .any(|a| (0..3).all(|i| a.lo[i] <= x[i] && x[i] <= a.hi[i]))
    };
    let (mut total, mut refused, mut violating) = (0, 0, 0);
    for q in (0..g.cells() as usize).step_by(3) {
        let k: Vec<i64> = {
            let mut r = q;
            (0..3)
                .map(|i| {
                    let v = (r % g.counts[i] as usize) as i64;
                    r /= g.counts[i] as usize;
                    v
                })
                .collect()
        };
        // The cells the sampling instants allow (inside the domain, away from the wall).
        if !c.safe.iter().any(|s| s.contains(&k)) || c.avoid.iter().any(|s| s.contains(&k)) {
            continue;
        }
        for p in 0..sys.modes.len() {
            let (v, w) = inputs(p);
            let mut f = vehicle(v, w);
            let mut leaves = false;
            'starts: for s in 0..9usize {
                let mut x: Vec<f64> = (0..3)
                    .map(|i| {
                        let u = if s == 8 { 0.5 } else { (s >> i & 1) as f64 };
                        (g.origin[i] + (k[i] as f64 + u) * g.widths[i])
                            .clamp(sys.domain.lo[i], sys.domain.hi[i])
                    })
                    .collect();
                for _ in 0..16 {
                    x = ode::integrate(&mut f, &x, c.tau_s / 16.0, 1e-10).unwrap().0;
                    if !ok(&x) {
                        leaves = true;
                        break 'starts;
                    }
                }
            }
            let holds = b.holds(p, &k);
            assert!(
                !(holds && leaves),
                "cell {k:?}, mode {}: kept, but a trajectory leaves the boxes",
                sys.modes[p].name
            );
            total += 1;
            refused += usize::from(!holds);
            violating += usize::from(leaves);
        }
    }
    eprintln!("{total} actions: {refused} refused, {violating} seen to leave the boxes");
    assert!(violating > 0 && refused >= violating);
    assert!(
        (refused - violating) * 20 <= total,
        "the tube refuses {} actions whose samples stay clear, of {total}",
        refused - violating
    );
    // The controller under `guarantee plant` and its closed loops.
    let plain = synth(VEHICLE);
    let s = synth(&spec);
    let (wp, w) = (
        s.controller.winning_states(),
        plain.controller.winning_states(),
    );
    eprintln!("winning: {wp} under guarantee plant, {w} at sampling instants only");
    assert!(wp > 0 && wp <= w);
    for q in 0..s.controller.points() {
        if !s.controller.is_winning(q) || q % 5 != 0 || s.controller.steps.as_ref().unwrap()[q] == 0
        {
            continue;
        }
        let mut rng = Rng(q as u64);
        let x0 = point_in(g, &s.controller.indices(q), &mut rng);
        let run =
            swc::closed_loop::cells::simulate(&s.covered, &s.controller, &x0, 500, true, NOMINAL);
        assert!(run.violation.is_none(), "from {x0:?}: {:?}", run.violation);
        assert!(run.arrived.is_some());
    }
}

/// SCOTS files of a controller on cells: the state grid is the cells' centres (SCOTS's grid
/// through the origin rebuilds them where they are multiples of the widths), and the
/// winning rows are the controller's, mode by mode; with a dwell time one file per (mode,
/// counter). A grid whose centres are off SCOTS's grid is refused with the shift that fixes it.
#[test]
fn scots_files_on_cells_hold_the_cells_and_the_allowed_modes() {
    // The coarse maze moved by half a cell: its centres on SCOTS's grid.
    let spec = VEHICLE.replace(
        "domain [0, 3] x [0, 3] x [-1.6, 1.6]",
        "domain [-0.1, 3.1] x [-0.1, 3.1] x [-1.7, 1.7]",
    );
    assert_ne!(spec, VEHICLE);
    let s = synth(&spec);
    let ctl = &s.controller;
    let g = ctl.cells.as_ref().unwrap();
    swc::emit::scots::on_scots_grid(g, &ctl.state_names).unwrap();
    let files = swc::emit::scots::files(ctl);
    assert_eq!(files.len(), 1);
    let parsed = swc::emit::scots::parse(&files[0].1).unwrap();
    assert_eq!(parsed.state_grid.points().unwrap(), g.counts);
    let first = parsed.state_grid.first_index().unwrap();
    for i in 0..3 {
        let x = first[i] as f64 * parsed.state_grid.eta[i];
        assert!((x - g.centre(i, 0)).abs() < 1e-12, "axis {i}: {x}");
    }
    assert_eq!(parsed.inputs as usize, ctl.modes());
    let rows: Vec<(u64, Vec<u64>)> = (0..ctl.states())
        .filter(|&q| ctl.is_winning(q))
        .map(|q| {
            let modes = (0..ctl.modes())
                .filter(|&p| ctl.is_allowed(q, p))
                .map(|p| p as u64)
                .collect();
            (q as u64, modes)
        })
        .collect();
    assert_eq!(parsed.winning, rows);
    // The double integrator's centres (−0.975, −0.925, …) are off SCOTS's grid of 0.05.
    let di = include_str!("../cases/ok/cells_double_integrator.sw");
    let spec = format!("{di}\ndwell 0.4\nsafe [-0.9, 0.9] x [-0.9, 0.9]");
    let s = synth(&spec);
    let g = s.controller.cells.as_ref().unwrap();
    let e = swc::emit::scots::on_scots_grid(g, &s.controller.state_names).unwrap_err();
    assert!(e.contains("shift its domain by -0.025"), "{e}");
    let files = swc::emit::scots::files(&s.controller);
    assert_eq!(files.len(), 5 * 2);
    assert_eq!(files[3].0, "_modepush[f=-0.5]_i1");
}
