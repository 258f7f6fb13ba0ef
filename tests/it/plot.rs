//! Controller maps (`swc::emit::plot`): PNG and SVG of the paper's examples at coarse
//! precision, with a closed-loop trajectory; what is refused.

use crate::common;

use std::path::{Path, PathBuf};

use swc::closed_loop::controller::Controller;
use swc::closed_loop::simulate::{Policy, Sample, simulate};
use swc::driver::{Synthesis, synthesize};
use swc::emit::plot::{Overlay, controller_map};

use common::spec;

fn synth(text: &str) -> Synthesis {
    synthesize(text, None, u128::MAX, &mut |_| {})
        .unwrap_or_else(|e| panic!("synthesis failed: {e:?}"))
}

fn dwell_coarse() -> String {
    let text = spec("dwell.sw");
    let fine = "precision eta = 1/(100*sqrt(2))";
    assert!(text.contains(fine));
    text.replace(fine, "precision eta = 1/(20*sqrt(2))")
}

/// `preferred` if its nearest lattice point is winning in some mode, else a winning lattice point.
fn winning_start(ctl: &Controller, preferred: &[f64]) -> Vec<f64> {
    let h = ctl.spacing;
    let index = |x: &[f64]| -> Option<usize> {
        let mut flat = 0;
        let mut stride = 1;
        for i in 0..2 {
            let d = (x[i] / h).round() as i64 - ctl.lo[i];
            if d < 0 || d >= ctl.shape[i] as i64 {
                return None;
            }
            flat += d as usize * stride;
            stride *= ctl.shape[i] as usize;
        }
        Some(flat)
    };
    let wins = |q: usize| (0..ctl.modes()).any(|p| ctl.is_winning(ctl.state_index(q, p, 0)));
    if index(preferred).is_some_and(wins) {
        return preferred.to_vec();
    }
    let q = (0..ctl.points())
        .find(|&q| wins(q))
        .expect("no winning state");
    let nx = ctl.shape[0] as usize;
    vec![
        (ctl.lo[0] + (q % nx) as i64) as f64 * h,
        (ctl.lo[1] + (q / nx) as i64) as f64 * h,
    ]
}

fn trajectory(s: &Synthesis, x0: &[f64], steps: usize) -> Vec<Sample> {
    let x0 = winning_start(&s.controller, x0);
    let t = simulate(&s.certified, &s.controller, &x0, None, steps, Policy::Lazy).unwrap();
    assert!(t.violation.is_none(), "{:?}", t.violation);
    assert!(t.samples.len() > 1);
    t.samples
}

fn temp_dir(name: &str) -> PathBuf {
    common::temp_dir(&format!("plot-{name}"))
}

/// Width and height from a PNG's IHDR, after checking the signature.
fn png_size(bytes: &[u8]) -> (u32, u32) {
    assert!(bytes.starts_with(b"\x89PNG\r\n\x1a\n"), "not a PNG");
    assert_eq!(&bytes[12..16], b"IHDR");
    let be = |b: &[u8]| u32::from_be_bytes([b[0], b[1], b[2], b[3]]);
    (be(&bytes[16..20]), be(&bytes[20..24]))
}

fn check_pictures(ctl: &Controller, traj: &[Sample], dir: &Path, stem: &str, panels: u32) {
    let png = dir.join(format!("{stem}.png"));
    let svg = dir.join(format!("{stem}.svg"));
    controller_map(ctl, &png, Some(traj), &Overlay::default()).unwrap();
    controller_map(ctl, &svg, Some(traj), &Overlay::default()).unwrap();
    controller_map(
        ctl,
        &dir.join(format!("{stem}_plain.svg")),
        None,
        &Overlay::default(),
    )
    .unwrap();

    let bytes = std::fs::read(&png).unwrap();
    let (w, h) = png_size(&bytes);
    assert!(
        (400 * panels..=1000 * panels.min(3)).contains(&w),
        "width {w}"
    );
    assert!((400..=2000).contains(&h), "height {h}");
    assert!(bytes.len() > 5_000, "{} bytes", bytes.len());

    let text = std::fs::read_to_string(&svg).unwrap();
    assert!(text.starts_with("<svg") || text.contains("<svg"));
    for name in &ctl.state_names {
        assert!(
            text.lines().any(|l| l.trim() == name.as_str()),
            "state name {name}"
        );
    }
    assert!(text.contains(&ctl.system), "system name");
    for label in ["uncontrollable", "mode 1 only", "mode 2 only", "both modes"] {
        assert!(text.contains(label), "legend entry {label}");
    }
    assert!(text.contains("trajectory, mode"), "trajectory legend");
    assert!(text.contains("<polyline") || text.contains("<line"));
    // The plain one has no trajectory entries.
    let plain = std::fs::read_to_string(dir.join(format!("{stem}_plain.svg"))).unwrap();
    assert!(!plain.contains("trajectory"));
    // No temporary files left behind.
    for e in std::fs::read_dir(dir).unwrap() {
        let name = e.unwrap().file_name().into_string().unwrap();
        assert!(!name.contains(".tmp"), "left over {name}");
    }
}

#[test]
fn boost_coarse_png_and_svg() {
    let s = synth(&spec("boost_coarse.sw"));
    assert_eq!(s.controller.dimension(), 2);
    let traj = trajectory(&s, &[1.5, 5.75], 200);
    let dir = temp_dir("boost");
    check_pictures(&s.controller, &traj, &dir, "boost_coarse", 1);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn dwell_coarse_png_and_svg() {
    let s = synth(&dwell_coarse());
    assert!(s.controller.dwell_steps.is_some());
    let traj = trajectory(&s, &[3.0, 2.0], 200);
    let dir = temp_dir("dwell");
    check_pictures(&s.controller, &traj, &dir, "dwell_coarse", 3);
    let text = std::fs::read_to_string(dir.join("dwell_coarse.svg")).unwrap();
    for caption in [
        "current mode 1, dwell time elapsed",
        "current mode 2, dwell time elapsed",
        "lazy controller",
        "keep current mode",
    ] {
        assert!(text.contains(caption), "{caption}");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn refused() {
    let s = synth(&spec("boost_coarse.sw"));
    let dir = temp_dir("refused");
    // Not a picture format.
    for name in ["map.txt", "map", "map.jpg"] {
        let e =
            controller_map(&s.controller, &dir.join(name), None, &Overlay::default()).unwrap_err();
        assert!(e.contains(".png or .svg"), "{e}");
        assert!(!dir.join(name).exists());
    }
    // A 3-D controller.
    let mut three = s.controller.clone();
    three.state_names.push("z".to_string());
    three.lo.push(0);
    three.shape.push(1);
    for name in ["map.png", "map.svg"] {
        let e = controller_map(&three, &dir.join(name), None, &Overlay::default()).unwrap_err();
        assert!(e.contains("2 state variables"), "{e}");
        assert!(e.contains("3"), "{e}");
        assert!(!dir.join(name).exists());
    }
    // A trajectory of the wrong dimension.
    let bad = [Sample {
        k: 0,
        x: vec![1.0, 2.0, 3.0],
        q: vec![1.0, 2.0, 3.0],
        mode: 0,
        counter: 0,
        distance: 0.0,
    }];
    assert!(
        controller_map(
            &s.controller,
            &dir.join("map.png"),
            Some(&bad),
            &Overlay::default()
        )
        .is_err()
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

/// The paper's Figs. 2 (right), 3 and 4 (left), the boost and dwell examples at full precision
/// (and at coarse precision), written to the temp dir to look at, with render times:
/// `cargo test --release --test it plot:: -- --ignored --nocapture`.
#[test]
#[ignore]
fn full_precision_pictures() {
    use std::time::Instant;
    let out = std::path::PathBuf::from(env!("CARGO_TARGET_TMPDIR"));
    let s = synth(&spec("boost.sw"));
    let traj = trajectory(&s, &[1.5, 5.75], 200);
    for (name, t) in [
        ("boost_map.png", None),
        ("boost_map_traj.png", Some(&traj[..])),
    ] {
        let t0 = Instant::now();
        controller_map(&s.controller, &out.join(name), t, &Overlay::default()).unwrap();
        println!("{name}: {:.3} s", t0.elapsed().as_secs_f64());
    }
    let t0 = Instant::now();
    controller_map(
        &s.controller,
        &out.join("boost_map.svg"),
        Some(&traj),
        &Overlay::default(),
    )
    .unwrap();
    println!("boost_map.svg: {:.3} s", t0.elapsed().as_secs_f64());

    for (name, text) in [
        ("boost_coarse_map.png", spec("boost_coarse.sw")),
        ("dwell_coarse_map.png", dwell_coarse()),
    ] {
        let s = synth(&text);
        let traj = trajectory(&s, &[3.0, 2.0], 200);
        controller_map(
            &s.controller,
            &out.join(name),
            Some(&traj),
            &Overlay::default(),
        )
        .unwrap();
    }

    let s = synth(&spec("dwell.sw"));
    let traj = trajectory(&s, &[3.0, 2.0], 200);
    let t0 = Instant::now();
    controller_map(
        &s.controller,
        &out.join("dwell_map.png"),
        Some(&traj),
        &Overlay::default(),
    )
    .unwrap();
    println!("dwell_map.png: {:.3} s", t0.elapsed().as_secs_f64());
    let t0 = Instant::now();
    controller_map(
        &s.controller,
        &out.join("dwell_map.svg"),
        Some(&traj),
        &Overlay::default(),
    )
    .unwrap();
    println!("dwell_map.svg: {:.3} s", t0.elapsed().as_secs_f64());
}

/// Three modes and a dwell time: one color per allowed set that occurs, a lazy panel.
#[test]
fn three_modes_with_dwell() {
    use swc::closed_loop::controller::Problem;
    use swc::syntax::ast::Semantics;
    let (nx, ny, modes, n) = (5usize, 4usize, 3usize, 2usize);
    let points = nx * ny;
    // Mask per (p, i, q): a pattern that makes every kind of lazy cell occur.
    let allowed: Vec<u8> = (0..modes * n * points)
        .map(|s| [0b000, 0b001, 0b011, 0b111, 0b100, 0b110][(s * 7 + s / points) % 6])
        .collect();
    let ctl = Controller {
        spec_hash: 0,
        system: "three".to_string(),
        state_names: vec!["a".to_string(), "b".to_string()],
        mode_names: vec!["x".to_string(), "y".to_string(), "z".to_string()],
        spacing: 0.5,
        eta: 0.25,
        epsilon: 1.0,
        tau_s: 1.0,
        lo: vec![-2, 0],
        shape: vec![nx as u64, ny as u64],
        dwell_steps: Some(n as u32),
        semantics: Semantics::Adversarial,
        problem: Problem::Safety,
        allowed: swc::closed_loop::controller::ModeSets::from_sets(allowed, modes),
        steps: None,
        cells: None,
    };
    let dir = temp_dir("three");
    let svg = dir.join("three.svg");
    controller_map(&ctl, &svg, None, &Overlay::default()).unwrap();
    controller_map(&ctl, &dir.join("three.png"), None, &Overlay::default()).unwrap();
    let text = std::fs::read_to_string(&svg).unwrap();
    for label in [
        "current mode z, dwell time elapsed",
        "mode x only",
        "modes x, y",
        "any mode",
        "uncontrollable",
        "lazy controller",
    ] {
        assert!(text.contains(label), "{label}");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Issue 16: a controller with more than two state variables is drawn as a 2-D slice; the
/// slice holds the 3-D controller's allowed sets at the fixed coordinate, state by state.
#[test]
fn slices_of_a_three_dimensional_controller() {
    let s = synth(&std::fs::read_to_string("tests/cases/ok/three_dimensional.sw").unwrap());
    let ctl = &s.controller;
    assert_eq!(ctl.dimension(), 3);
    let at = [None, None, Some(0.5)];
    for (a, b) in [(0, 1), (0, 2), (2, 1)] {
        let (map, overlay) =
            swc::emit::plot::view(ctl, Some(&s.certified.system), (a, b), &at).unwrap();
        assert_eq!(map.dimension(), 2);
        assert_eq!(
            map.state_names,
            vec![ctl.state_names[a].clone(), ctl.state_names[b].clone()]
        );
        let title = overlay.slice.clone().unwrap();
        let fixed = (0..3).find(|j| *j != a && *j != b).unwrap();
        assert!(title.contains(&ctl.state_names[fixed]), "{title}");
        // Every state of the slice is the 3-D state with the fixed index.
        let kf = if fixed == 2 {
            (0.5 / ctl.spacing).round() as i64
        } else {
            ctl.lo[fixed] + (ctl.shape[fixed] as i64 - 1) / 2
        };
        for q in 0..map.points() {
            let k2 = map.indices(q);
            let mut k = vec![0i64; 3];
            k[a] = k2[0];
            k[b] = k2[1];
            k[fixed] = kf;
            let q3 = ctl.flat_index(&k).unwrap();
            assert_eq!(map.mask(q), ctl.mask(q3), "slice point {k:?}");
        }
        let dir = temp_dir("slice");
        controller_map(&map, &dir.join(format!("slice_{a}{b}.png")), None, &overlay).unwrap();
    }
    // Through the CLI: synth draws the default slice, plot the one asked for.
    let dir = temp_dir("slice_cli");
    let (bin, png) = (dir.join("t.bin"), dir.join("t.svg"));
    let (code, _, err) = common::swc(&[
        "synth",
        "tests/cases/ok/three_dimensional.sw",
        "-o",
        bin.to_str().unwrap(),
        "-o",
        png.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(
        std::fs::read_to_string(&png)
            .unwrap()
            .contains("slice z = ")
    );
    let (code, _, err) = common::swc(&[
        "plot",
        bin.to_str().unwrap(),
        "-o",
        png.to_str().unwrap(),
        "--axes",
        "x,z",
        "--at",
        "y=0.2",
        "--spec",
        "tests/cases/ok/three_dimensional.sw",
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(
        std::fs::read_to_string(&png)
            .unwrap()
            .contains("slice y = ")
    );
    let (code, _, err) = common::swc(&[
        "plot",
        bin.to_str().unwrap(),
        "-o",
        png.to_str().unwrap(),
        "--at",
        "w=1",
    ]);
    assert_eq!(code, 2);
    assert!(err.contains("no state variable `w`"), "{err}");
}

/// Issue 16: a state variable's label from the spec is the picture's axis title.
#[test]
fn labels_from_the_spec_title_the_axes() {
    let dir = temp_dir("labels");
    let svg = dir.join("l.svg");
    let (code, _, err) = common::swc(&[
        "synth",
        "tests/cases/ok/labels.sw",
        "-o",
        svg.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    let text = std::fs::read_to_string(&svg).unwrap();
    assert!(text.contains("position [m]") && text.contains("velocity [m/s]"));
}
