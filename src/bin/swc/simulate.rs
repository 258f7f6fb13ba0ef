//! `swc simulate`: the closed loop on the real dynamics from a start, every guarantee checked at
//! every sampling instant (and at dense points between them), the trajectory as CSV.

use crate::args::{DisturbanceArg, NoiseArg, PolicyArg};
use crate::input::Input;
use std::io::Write;
use std::process::ExitCode;
use swc::{driver, report};

pub use crate::args::SimulateArgs as Args;

/// `swc simulate SPEC CTRL --from X`.
pub fn simulate(input: &Input, args: Args) -> ExitCode {
    if driver::is_uncertified(&input.src.text) {
        return crate::cover::simulate(input, args);
    }
    let Args {
        controller,
        from,
        mode,
        steps,
        policy,
        output,
        dense,
        disturbance,
        noise,
        seed,
    } = args;
    let path = input.path.as_path();
    let mut out = std::io::stdout().lock();
    if let Some(o) = &output {
        let file = (o.clone(), o.clone());
        if let Err(e) = swc::emit::outputs::check(&[path, &controller], &[file]) {
            err_line!("error: {e}");
            return ExitCode::from(1);
        }
    }
    let (c, ctl) = match input.checked_with_controller(&controller) {
        Ok(pair) => pair,
        Err(code) => return code,
    };
    let mode0 = match &mode {
        None => None,
        Some(m) => match ctl.mode_names.iter().position(|x| x == m) {
            Some(p) => Some(p),
            None => {
                err_line!(
                    "error: no mode `{m}`; the modes are {}",
                    ctl.mode_names.join(", ")
                );
                return ExitCode::from(2);
            }
        },
    };
    let policy = match policy {
        PolicyArg::Lazy => swc::closed_loop::simulate::Policy::Lazy,
        PolicyArg::First => swc::closed_loop::simulate::Policy::First,
    };
    // The trajectory is held in memory (and its CSV text with -o): refuse, before
    // running, what would not fit in half the RAM. Per point: n coordinates, the
    // symbolic state and bookkeeping (~16n + 64 bytes), twice that with the CSV.
    let n = ctl.dimension() as u128;
    let points = (steps as u128 + 1) * (dense.max(1) as u128);
    let per_point = (16 * n + 64) * if output.is_some() { 3 } else { 1 };
    let need = points.saturating_mul(per_point);
    let budget = driver::default_memory_budget();
    if need > budget {
        err_line!(
            "error: --steps {steps} with --dense {dense} would hold {} points ({} of trajectory), more than the budget of {}: simulate fewer periods (or fewer dense points), in several runs if needed",
            report::count(points),
            report::bytes(need),
            report::bytes(budget)
        );
        return ExitCode::from(2);
    }
    use swc::closed_loop::simulate::{Disturbance, Perturbation};
    let has_disturbance = c.system.modes.iter().any(|m| m.disturbance.is_some());
    let perturbation = Perturbation {
        disturbance: match disturbance {
            Some(DisturbanceArg::Random) => Disturbance::Random,
            Some(DisturbanceArg::Worst) => Disturbance::Worst,
            Some(DisturbanceArg::Zero) => Disturbance::Zero,
            None if has_disturbance => Disturbance::Random,
            None => Disturbance::Zero,
        },
        noise: match noise {
            Some(NoiseArg::Random) => true,
            Some(NoiseArg::Zero) => false,
            None => c.system.measurement.is_some(),
        },
        seed,
    };
    let t = match swc::closed_loop::simulate::simulate_perturbed(
        &c,
        &ctl,
        &from,
        mode0,
        steps,
        policy,
        dense,
        perturbation,
    ) {
        Ok(t) => t,
        Err(e) => {
            use swc::closed_loop::simulate::StartError::*;
            err_line!(
                "error: cannot start from {from:?}: {}",
                match e {
                    Dimension { expected, found } =>
                        format!("the spec has {expected} state variables, --from gives {found}"),
                    OutsideDomain =>
                        "its nearest lattice point is outside the controller's domain".into(),
                    NotWinning => match mode0 {
                        Some(p) => format!(
                            "it is not in the controller's winning set in mode {}",
                            ctl.mode_names[p]
                        ),
                        None => "it is not in the controller's winning set in any mode".into(),
                    },
                    NoSuchMode(p) => format!("no mode {p}"),
                }
            );
            if matches!(e, NotWinning | OutsideDomain) {
                if let Some((x, p)) =
                    swc::closed_loop::simulate::nearest_winning_start(&ctl, &from, mode0)
                {
                    let at = x.iter().map(|v| v.to_string()).collect::<Vec<_>>();
                    err_line!(
                        "  the nearest winning start is [{}] in mode {}: --from {} --mode {}",
                        at.join(", "),
                        ctl.mode_names[p],
                        at.join(","),
                        ctl.mode_names[p]
                    );
                } else {
                    err_line!("  no state of this controller is winning");
                }
            }
            return ExitCode::from(1);
        }
    };
    if let Some(path) = &output {
        let csv = swc::closed_loop::simulate::csv(&t, &ctl.state_names, &ctl.mode_names, ctl.tau_s);
        if let Err(e) = swc::emit::write_atomic(path, csv.as_bytes()) {
            err_line!("error: cannot write `{}`: {e}", path.display());
            return ExitCode::from(1);
        }
    }
    let run = report::SimulationRun {
        x0: &from,
        steps,
        mode0,
        perturbation,
        has_disturbance,
        own_plant: false,
        dense,
    };
    let _ = write!(out, "{}", report::simulation_text(&c, &ctl, &t, &run));
    match &t.violation {
        None => ExitCode::SUCCESS,
        Some(v) => {
            err_line!("error: a guarantee was broken: {v}");
            ExitCode::from(1)
        }
    }
}
