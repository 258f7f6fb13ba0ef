//! What the commands print, text for people and JSON for machines, one module per command:
//! [`check`] (the `swc check` report; keys in docs/check-json.md), [`synth`] (the summary of
//! `swc synth`), [`info`] (`swc info`), [`simulation`] (`swc simulate`), [`ranks`] (the ranks of a
//! distributed synthesis). Numbers in text are printed to six significant digits
//! (`numfmt`), so golden files do not depend on the last bits of libm.

mod check;
mod cover;
mod info;
mod ranks;
mod simulation;
mod synth;

use crate::numfmt::{Toward, bound, digits_for, distinct};
pub use crate::numfmt::{bytes, ceil_sig, count, floor_sig, num};
pub use check::{certificate_snippet, json, json_with, text, text_with};
pub use cover::{cover_json, cover_synth_json, cover_synth_text, cover_text};
pub use info::info_text;
pub use ranks::{ranks_check_json, ranks_check_text, ranks_json, ranks_text};
pub use simulation::{SimulationRun, simulation_text};
pub use synth::{mode_set, synth_json, synth_json_with, synth_text, synth_text_with};

use crate::certify::Certified;

pub(crate) fn vector(v: impl IntoIterator<Item = f64>) -> String {
    let parts: Vec<String> = v.into_iter().map(num).collect();
    format!("[{}]", parts.join(", "))
}

pub(crate) fn matrix(m: &nalgebra::DMatrix<f64>) -> String {
    let rows: Vec<String> = (0..m.nrows())
        .map(|i| vector((0..m.ncols()).map(|j| m[(i, j)])))
        .collect();
    format!("[{}]", rows.join(", "))
}

pub(crate) fn interval_box(lo: &[f64], hi: &[f64]) -> String {
    lo.iter()
        .zip(hi)
        .map(|(l, h)| format!("[{}, {}]", distinct(*l, *h), distinct(*h, *l)))
        .collect::<Vec<_>>()
        .join(" × ")
}

/// A box the plant is promised to stay in (or reach), printed so the promise stays true:
/// each lower end rounded down, each upper end up, with the digits a narrow side needs.
pub(crate) fn outward_box(lo: &[f64], hi: &[f64]) -> String {
    rounded_box(lo, hi, Toward::Down, Toward::Up)
}

/// A box the plant is promised to avoid, printed inside the proven one.
pub(crate) fn inward_box(lo: &[f64], hi: &[f64]) -> String {
    rounded_box(lo, hi, Toward::Up, Toward::Down)
}

fn rounded_box(lo: &[f64], hi: &[f64], low: Toward, high: Toward) -> String {
    lo.iter()
        .zip(hi)
        .map(|(l, h)| {
            let sig = digits_for(*l, *h);
            format!("[{}, {}]", bound(*l, sig, low), bound(*h, sig, high))
        })
        .collect::<Vec<_>>()
        .join(" × ")
}

pub(crate) fn problem_kind(c: &Certified) -> &'static str {
    c.system.problem.name()
}

/// What the plant is promised about the target ⊕ ε, at sampling instants.
pub fn target_promise(problem: crate::model::Problem) -> &'static str {
    use crate::model::Problem;
    match problem {
        Problem::Safety | Problem::ReachAvoid => {
            "reaches   {} (at a sampling instant, within the start's steps-to-target)"
        }
        Problem::ReachStay => {
            "reaches and then never leaves {} (at every sampling instant from the start's steps-to-target on)"
        }
        Problem::Recurrence => {
            "visits    {} again and again (at sampling instants; the first visit within the start's steps, each next one within 1 + the controller's largest steps)"
        }
    }
}

/// "[a, b] × [c, d]" for an interval box.
pub(crate) fn box_text(b: &[crate::numerics::interval::Interval]) -> String {
    b.iter()
        .map(|i| format!("[{}, {}]", num(i.lo()), num(i.hi())))
        .collect::<Vec<_>>()
        .join(" × ")
}
