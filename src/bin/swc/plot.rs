//! `swc plot`: a controller map (PNG or SVG), a slice through the other state variables, with the
//! spec's boxes and a simulated trajectory drawn on it.

use crate::input::{load, read_limited};
use std::io::Write;
use std::process::ExitCode;
use swc::{diag, driver, report};

/// The largest trajectory CSV `swc plot --trajectory` reads.
const TRAJECTORY_LIMIT: u64 = 1 << 30;

/// `swc plot CTRL -o map.png [--trajectory traj.csv]`.
pub fn plot(
    controller: &std::path::Path,
    output: &std::path::Path,
    trajectory: Option<&std::path::Path>,
    spec: Option<&std::path::Path>,
    axes: &[String],
    at: &[String],
    colour: bool,
) -> ExitCode {
    let inputs: Vec<&std::path::Path> = [Some(controller), trajectory, spec]
        .into_iter()
        .flatten()
        .collect();
    let file = (output.to_path_buf(), output.to_path_buf());
    if let Err(e) = swc::emit::outputs::check(&inputs, &[file]) {
        err_line!("error: {e}");
        return ExitCode::from(1);
    }
    let ctl = match load(controller) {
        Ok(c) => c,
        Err(code) => return code,
    };

    let index = |name: &str| -> Result<usize, ExitCode> {
        ctl.state_names
            .iter()
            .position(|x| x == name)
            .ok_or_else(|| {
                err_line!(
                    "error: no state variable `{name}`; the controller's are {}",
                    ctl.state_names.join(", ")
                );
                ExitCode::from(2)
            })
    };
    let pair = match axes {
        [] => (0, 1),
        [x, y] => match (index(x), index(y)) {
            (Ok(a), Ok(b)) => (a, b),
            (Err(code), _) | (_, Err(code)) => return code,
        },
        _ => {
            err_line!(
                "error: --axes takes two state variables, e.g. --axes {}",
                ctl.state_names.join(",")
            );
            return ExitCode::from(2);
        }
    };
    let mut cut = vec![None; ctl.dimension()];
    for item in at {
        let Some((name, value)) = item.split_once('=') else {
            err_line!(
                "error: --at takes name=value, e.g. --at {}=0; got `{item}`",
                ctl.state_names.last().map_or("x", |s| s)
            );
            return ExitCode::from(2);
        };
        let j = match index(name.trim()) {
            Ok(j) => j,
            Err(code) => return code,
        };
        match value.trim().parse::<f64>() {
            Ok(v) if v.is_finite() => cut[j] = Some(v),
            _ => {
                err_line!("error: --at {item}: `{value}` is not a number");
                return ExitCode::from(2);
            }
        }
    }
    let certified = match spec {
        None => None,
        Some(path) => {
            let text = match read_limited(path, swc::syntax::MAX_SOURCE as u64 + 1) {
                Ok(b) => b,
                Err(e) => {
                    err_line!("error: cannot read `{}`: {e}", path.display());
                    return ExitCode::from(1);
                }
            };
            let src = match driver::decode(&path.display().to_string(), &text) {
                Ok(s) => s,
                Err((s, errors)) => {
                    err_text!("{}", diag::render(&errors, &s.name, &s.text, colour, 100));
                    return ExitCode::from(1);
                }
            };
            if swc::closed_loop::controller::spec_hash(&src.text) != ctl.spec_hash {
                err_line!(
                    "error: `{}` was synthesized from another spec than `{}`; run `swc synth` again",
                    controller.display(),
                    path.display()
                );
                return ExitCode::from(1);
            }
            // The spec's boxes: from its model (a spec without a certificate included).
            let checked = if driver::is_uncertified(&src.text) {
                driver::check_cover(&src.text).map(|c| c.system)
            } else {
                driver::check(&src.text).map(|c| c.system)
            };
            match checked {
                Ok(c) => Some(c),
                Err(errors) => {
                    err_text!(
                        "{}",
                        diag::render(&errors, &src.name, &src.text, colour, 100)
                    );
                    return ExitCode::from(1);
                }
            }
        }
    };
    let (map, overlay) = match swc::emit::plot::view(&ctl, certified.as_ref(), pair, &cut) {
        Ok(v) => v,
        Err(e) => {
            err_line!("error: cannot draw `{}`: {e}", output.display());
            return ExitCode::from(1);
        }
    };
    let samples = match trajectory {
        None => None,
        Some(t) => {
            // A trajectory CSV is at most 1 GiB (a million-period run is about 60 MiB).
            let text = match read_limited(t, TRAJECTORY_LIMIT + 1).and_then(|b| {
                if b.len() as u64 > TRAJECTORY_LIMIT {
                    return Err(std::io::Error::other("larger than 1 GiB"));
                }
                String::from_utf8(b).map_err(|_| std::io::Error::other("not UTF-8 text"))
            }) {
                Ok(s) => s,
                Err(e) => {
                    err_line!("error: cannot read `{}`: {e}", t.display());
                    return ExitCode::from(1);
                }
            };
            // What parsing will hold, against the budget (issue 27: a 999 MiB CSV aborted the
            // process allocating 5 GiB): every line becomes a sample with two state vectors.
            let lines = text.bytes().filter(|&b| b == b'\n').count() as u128 + 1;
            let per_sample = std::mem::size_of::<swc::closed_loop::simulate::Sample>() as u128
                + 2 * (8 * ctl.dimension() as u128 + 16);
            let need = lines * per_sample + text.len() as u128;
            let budget = driver::default_memory_budget();
            if need > budget {
                err_line!(
                    "error: `{}` holds {} lines, about {} once read, more than the memory budget of {}: plot a shorter run (`swc simulate --steps`)",
                    t.display(),
                    report::count(lines),
                    report::bytes(need),
                    report::bytes(budget)
                );
                return ExitCode::from(1);
            }
            match swc::closed_loop::simulate::parse_csv(&text, &ctl.state_names, &ctl.mode_names) {
                Ok(s) => Some(s),
                Err(e) => {
                    err_line!("error: `{}`: {e}", t.display());
                    return ExitCode::from(1);
                }
            }
        }
    };
    // The trajectory on the picture's two axes.
    let samples = samples.map(|t| {
        t.into_iter()
            .map(|mut s| {
                if s.x.len() == ctl.dimension() {
                    s.x = vec![s.x[pair.0], s.x[pair.1]];
                }
                s
            })
            .collect::<Vec<_>>()
    });
    match swc::emit::plot::controller_map(&map, output, samples.as_deref(), &overlay) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            err_line!("error: cannot draw `{}`: {e}", output.display());
            ExitCode::from(1)
        }
    }
}
