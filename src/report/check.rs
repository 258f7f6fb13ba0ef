//! The `swc check` report: a text page a control engineer reads at a glance, and the same facts
//! as JSON for machines (keys documented in docs/check-json.md).

use super::{
    box_text, interval_box, inward_box, matrix, outward_box, problem_kind, target_promise, vector,
};
use crate::certify::{Certified, Theorem};
use crate::closed_loop::guarantee::guarantees;
use crate::lattice::IndexBox;
use crate::numfmt::{Toward, bound, bytes, count, distinct, num};
use serde_json::{Value, json};
use std::fmt::Write;

/// What `swc synth` will build with its defaults (`--abstraction auto`, the default budget).
fn plan(c: &Certified) -> crate::driver::Plan {
    crate::driver::plan(
        c,
        crate::driver::Graph::Auto,
        crate::driver::default_memory_budget(),
    )
    .expect("auto always has a plan")
}

/// The text report of `swc check`, for what `swc synth` builds by default.
pub fn text(c: &Certified) -> String {
    text_with(c, &plan(c))
}

/// [`text`] for the abstraction and estimate of `plan` (`swc check --abstraction`).
pub fn text_with(c: &Certified, plan: &crate::driver::Plan) -> String {
    let s = &c.system;
    let mut o = String::new();
    let names: Vec<&str> = s.states.iter().map(|v| v.name.as_str()).collect();
    let nonlinear = c.modes.iter().filter(|m| m.affine().is_none()).count();
    let plural = |k: usize| if k == 1 { "" } else { "s" };
    let kinds = if nonlinear == 0 {
        format!("{} affine mode{}", s.modes.len(), plural(s.modes.len()))
    } else {
        format!(
            "{} affine and {nonlinear} nonlinear mode{}",
            s.modes.len() - nonlinear,
            plural(nonlinear)
        )
    };
    let _ = writeln!(
        o,
        "system {} — {} state variable{} ({}), {kinds}",
        s.name,
        s.states.len(),
        plural(s.states.len()),
        names.join(", "),
    );

    if nonlinear == 0 {
        let _ = writeln!(o, "\nmodes (ẋ = A x + b)");
    } else {
        let _ = writeln!(
            o,
            "\nmodes (affine: ẋ = A x + b; nonlinear: ẋ = f(x), proven on R)"
        );
    }
    // The names' column as wide as the longest (at least 4), the lines under a mode indented
    // to the text after it.
    let w = s
        .modes
        .iter()
        .map(|m| m.name.chars().count())
        .max()
        .unwrap_or(0)
        .max(4);
    let pad = " ".repeat(8 + w);
    for (p, m) in c.modes.iter().enumerate() {
        let name = &s.modes[p].name;
        match (m.affine(), m.nonlinear()) {
            (Some((a, b, _)), _) => {
                let _ = writeln!(o, "  mode {name:<w$} A = {}", matrix(a));
                let _ = writeln!(o, "{pad}b = {}", vector(b.iter().copied()));
                let _ = writeln!(o, "{pad}κ_{name} = {}", num(m.kappa));
            }
            (None, Some(nl)) => {
                let _ = writeln!(o, "  mode {name:<w$} nonlinear");
                let _ = writeln!(
                    o,
                    "{pad}κ_{name} = {}   (proven on R: {}; smallest rate at a box centre {}; worst box {})",
                    num(m.kappa),
                    crate::diag::plural(nl.proof.boxes, "box", "boxes"),
                    num(nl.proof.kappa_estimate),
                    box_text(&nl.proof.worst)
                );
                let _ = writeln!(
                    o,
                    "{pad}flow: Taylor degree {}, {} of {}; e ≤ {} (per step: remainder {}, rounding {})",
                    nl.flow.order,
                    crate::diag::plural(nl.flow.steps, "step", "steps"),
                    num(nl.flow.h),
                    num(nl.post_error),
                    num(nl.remainder),
                    num(nl.rounding)
                );
            }
            (None, None) => {}
        }
    }
    if let Some(r) = &c.region {
        // Which proof bounds R: the reach tubes (intersected with the speed bound where that
        // closes too), or the speed bound alone where a tube was not proven.
        let how = if r.tube.is_some() {
            "every trajectory of one period from the domain ⊕ ε, enclosed by validated reach tubes, ⊕ a margin"
        } else {
            "the domain ⊕ ε ⊕ one period of motion at the largest speed ⊕ a margin"
        };
        let _ = writeln!(
            o,
            "  region R = {}\n            ({how}: every plant state that matters)",
            box_text(&r.region)
        );
        // η given: R was built for a guess of ε, until the ε it needs was within the guess.
        if !r.settling.is_empty() {
            let _ = writeln!(
                o,
                "            ε settled in {} (R built for a guess of ε; accepted once the ε it needs is at most the guess):",
                crate::diag::plural(r.settling.len(), "round", "rounds")
            );
            for s in &r.settling {
                let _ = writeln!(
                    o,
                    "              ε {} → R {} → κ {} → needs ε {}{}",
                    num(s.guess),
                    box_text(&s.region),
                    num(s.kappa),
                    num(s.needed),
                    if s.needed <= s.guess {
                        " ≤ the guess: settled"
                    } else {
                        ""
                    }
                );
            }
        }
    }

    let common = c.matrices.len() == 1;
    let _ = writeln!(
        o,
        "\ncertificate  {} quadratic, V(x,y) = √((x−y)ᵀM(x−y))",
        if common { "common" } else { "multiple" }
    );
    for (i, mc) in c.matrices.iter().enumerate() {
        let label = if common {
            "M".to_string()
        } else {
            format!("M[{}]", s.modes[i].name)
        };
        let _ = writeln!(
            o,
            "  {label:<6} = {}   eigenvalues in [{}, {}]",
            matrix(&mc.m),
            num(mc.spectrum.min),
            num(mc.spectrum.max)
        );
    }
    if let Some(f) = &c.found {
        let _ = writeln!(
            o,
            "  found by semidefinite programming, then checked like a given one"
        );
        if f.no_common {
            let _ = writeln!(
                o,
                "  no common quadratic certificate exists (the LMIs are infeasible with μ = 1)"
            );
        }
        use crate::certify::Objective;
        let _ = writeln!(
            o,
            "  search objective: {}",
            match f.objective {
                Objective::Factor => "maximise (1 − e^{−κτs})·α/γ, the η/ε of Thm 4.1",
                Objective::DwellBound =>
                    "minimise the dwell bound ln μ / κ (no dwell given: the shortest admissible dwell)",
                Objective::DwellFactor =>
                    "maximise the factor of eq. (4.3) at τd = N·τs, the η/ε of Thm 4.2",
            }
        );
        let _ = writeln!(
            o,
            "  best found: {} = {}{}",
            match f.objective {
                Objective::DwellBound => "ln μ / κ",
                _ => "f",
            },
            num(f.value),
            match f.objective {
                Objective::DwellBound => String::new(),
                _ => format!(" (ε/η = {})", num(1.0 / f.value)),
            }
        );
        if f.common_chosen {
            let _ = writeln!(
                o,
                "  the common certificate does better than multiple ones here, and is used"
            );
        }
        let _ = writeln!(o, "  search: {} SDPs in {:.2} s", f.solves, f.seconds);
        if let Some(p) = &f.polytope {
            use crate::certify::polytope::Kind;
            let _ = writeln!(
                o,
                "  on the Jacobians of the nonlinear modes over R = {} (built for ε {}):",
                p.region
                    .iter()
                    .map(|(a, b)| format!("[{}, {}]", num(*a), num(*b)))
                    .collect::<Vec<_>>()
                    .join(" × "),
                num(p.epsilon)
            );
            for (mode, kind, matrices, cells) in &p.modes {
                let _ = writeln!(
                    o,
                    "    mode {}: {matrices} {} on a grid of {cells} cells",
                    s.modes[*mode].name,
                    match kind {
                        Kind::Vertices => "vertex matrices of the interval Jacobian",
                        Kind::Samples => "Jacobians at the centres of the cells",
                    }
                );
            }
            let _ = writeln!(
                o,
                "  (each round searches on the interval Jacobians' vertices and on samples, checks both, keeps the smaller abstraction)"
            );
            if p.rounds > 1 {
                let _ = writeln!(
                    o,
                    "  {} rounds of search and check, each on the R the previous one settled on; round {} kept (the smallest abstraction)",
                    p.rounds, p.kept
                );
            }
        }
    }
    let _ = writeln!(
        o,
        "  α(s) = {} s   ᾱ(s) = {} s   γ(s) = {} s   μ = {}",
        num(c.alpha_lower),
        num(c.alpha_upper),
        num(c.gamma),
        num(c.mu)
    );
    if c.kappa < c.kappa_computed {
        let _ = writeln!(
            o,
            "  κ = {} (claimed; min κ_p = {}, mode {})",
            num(c.kappa),
            num(c.kappa_computed),
            s.modes[c.kappa_mode].name
        );
    } else {
        let _ = writeln!(
            o,
            "  κ = min κ_p = {} (mode {})",
            num(c.kappa),
            s.modes[c.kappa_mode].name
        );
    }

    let (title, cond) = match c.theorem {
        Theorem::CommonLyapunov => ("4.1 (common δ-GAS Lyapunov function)", "4.1"),
        Theorem::MultipleLyapunovDwell => (
            if common {
                "4.2 (common δ-GAS Lyapunov function, μ = 1, with dwell time)"
            } else {
                "4.2 (multiple δ-GAS Lyapunov functions with dwell time)"
            },
            "4.3",
        ),
    };
    let _ = writeln!(o, "\ntheorem {title}: all conditions hold");
    let _ = writeln!(
        o,
        "  ✓ (2.1)  α(‖x−y‖) ≤ V(x,y) ≤ ᾱ(‖x−y‖): M positive definite, λmin = {}",
        num(c
            .matrices
            .iter()
            .map(|m| m.spectrum.min)
            .fold(f64::INFINITY, f64::min))
    );
    let kappas: Vec<String> = c
        .modes
        .iter()
        .enumerate()
        .map(|(p, m)| format!("κ_{} = {}", s.modes[p].name, num(m.kappa)))
        .collect();
    let _ = writeln!(
        o,
        "  ✓ (2.2)  V decreases along every mode: {} > 0",
        kappas.join(", ")
    );
    if c.theorem == Theorem::MultipleLyapunovDwell {
        let _ = writeln!(
            o,
            "  ✓ (2.4)  V_p ≤ μ·V_p' for all modes p, p': μ = {}",
            num(c.mu)
        );
        let n = c.dwell_steps.unwrap_or(1);
        let bound = c.dwell_bound.unwrap_or(0.0);
        let smallest = crate::certify::smallest_dwell(bound, c.tau_s);
        let _ = writeln!(
            o,
            "  ✓ dwell  τd = N·τs = {} > ln μ / κ = {}; N = {n} (smallest admissible τd: {})",
            num(c.tau_d.unwrap_or(0.0)),
            num(bound),
            num(smallest)
        );
    }
    let _ = writeln!(
        o,
        "  ✓ (3.1)  |V(x,y) − V(x,z)| ≤ γ(‖y−z‖) with γ(s) = {} s",
        num(c.gamma)
    );
    match &c.robust {
        None => {
            let _ = writeln!(
                o,
                "  ✓ ({cond})  η + e ≤ ε / {} (η + e = {}, ε = {})",
                num(1.0 / c.factor),
                num(c.eta + c.flow_error),
                num(c.epsilon)
            );
        }
        Some(r) => {
            let (f1, f2) = r.conditions.factors;
            let _ = writeln!(
                o,
                "  ✓ ({cond}), robust  γ(η + e) + d ≤ {}α(ε): η + e + d/γ = {} ≤ ε / {}",
                if c.tau_d.is_some() {
                    "(1/μ − e^{−κτd})/(1 − e^{−κτd})·(1 − e^{−κτs})·"
                } else {
                    "(1 − e^{−κτs})·"
                },
                num(c.eta + c.flow_error + r.shifts.0),
                num(1.0 / f1)
            );
            let _ = writeln!(
                o,
                "  ✓ ({cond}), initial  ᾱ(η + e + ‖z‖) ≤ α(ε): η + e + ‖z‖ = {} ≤ ε / {}",
                num(c.eta + c.flow_error + r.shifts.1),
                num(1.0 / f2)
            );
        }
    }

    let _ = writeln!(o, "\nprecision");
    let _ = writeln!(o, "  τs          {}", num(c.tau_s));
    if let Some(td) = c.tau_d {
        let _ = writeln!(
            o,
            "  τd          {} (N = {})",
            num(td),
            c.dwell_steps.unwrap_or(1)
        );
    }
    if c.robust.is_none() {
        let _ = writeln!(o, "  ε/η         {}", num(1.0 / c.factor));
    }
    let given = |g: bool| if g { "given" } else { "derived" };
    let _ = writeln!(o, "  η           {} ({})", num(c.eta), given(c.eta_given));
    let _ = writeln!(
        o,
        "  ε           {} ({})",
        num(c.epsilon),
        if c.epsilon_given {
            "given"
        } else if c.epsilon_search.is_some() {
            "searched: the fewest lattice points"
        } else {
            "best for this η"
        }
    );
    if let Some(search) = &c.epsilon_search {
        let _ = writeln!(
            o,
            "  ε searched (`epsilon auto`): {} values, each the whole check with that ε given:",
            search.tried.len()
        );
        // By ε, from the largest (the order tried is in `--json`).
        let mut tried: Vec<_> = search.tried.iter().collect();
        tried.sort_by(|a, b| b.epsilon.total_cmp(&a.epsilon));
        for t in tried {
            let _ = writeln!(
                o,
                "    ε {:<10} {}{}",
                num(t.epsilon),
                match &t.outcome {
                    Ok((eta, points)) if *points == u128::MAX =>
                        format!("η {}, past the lattice's index range", num(*eta)),
                    Ok((eta, points)) =>
                        format!("η {}, {} lattice points", num(*eta), count(*points)),
                    Err(code) => format!("refused ({code})"),
                },
                if t.epsilon == search.kept && t.outcome.is_ok() {
                    "   ← kept"
                } else {
                    ""
                }
            );
        }
        if search.at_largest {
            let _ = writeln!(
                o,
                "  (the largest ε tried, the domain's width: the lattice still shrank there; give ε to choose the precision)"
            );
        }
    }
    if c.eta_given && c.epsilon_given {
        let _ = writeln!(
            o,
            "  best ε      {} (for this η)",
            num(match &c.robust {
                None => (c.eta + c.flow_error) / c.factor,
                Some(r) => r.conditions.epsilon_for(c.eta, c.flow_error),
            })
        );
    }

    let _ = writeln!(
        o,
        "  e           {} (flow error, added to η)",
        num(c.flow_error)
    );
    if let Some(r) = &c.robust {
        robust_section(&mut o, s, r);
    }

    let n = s.dimension();
    let _ = writeln!(
        o,
        "\nlattice [ℝ{}]_η, spacing 2η/√n = {}",
        superscript(n),
        num(c.lattice.spacing)
    );
    let shape = c.lattice.shape();
    let rows: Vec<[String; 4]> = (0..n)
        .map(|i| {
            [
                names[i].to_string(),
                format!(
                    "[{}, {}]",
                    distinct(s.domain.lo[i], s.domain.hi[i]),
                    distinct(s.domain.hi[i], s.domain.lo[i])
                ),
                format!("indices {}..{}", c.lattice.lo[i], c.lattice.hi[i]),
                format!("{} points", count(shape[i] as u128)),
            ]
        })
        .collect();
    let widths: Vec<usize> = (0..4)
        .map(|j| rows.iter().map(|r| r[j].chars().count()).max().unwrap_or(0))
        .collect();
    for r in &rows {
        let cells: Vec<String> = r
            .iter()
            .zip(&widths)
            .map(|(cell, w)| format!("{cell}{}", " ".repeat(w - cell.chars().count())))
            .collect();
        let _ = writeln!(o, "  {}", cells.join("   ").trim_end());
    }
    let dims: Vec<String> = shape.iter().map(|k| k.to_string()).collect();
    let _ = writeln!(
        o,
        "  lattice points    {} ({})",
        count(c.lattice_points),
        dims.join(" × ")
    );
    match c.dwell_steps {
        Some(k) => {
            let _ = writeln!(
                o,
                "  symbolic states   {} (points × {} modes × N = {k})",
                count(c.symbolic_states),
                s.modes.len()
            );
        }
        None => {
            let _ = writeln!(o, "  symbolic states   {}", count(c.symbolic_states));
        }
    }
    let _ = writeln!(
        o,
        "  memory estimate   {} ({} bytes; {} abstraction)",
        bytes(plan.estimate),
        count(plan.estimate),
        if plan.implicit { "implicit" } else { "stored" }
    );

    let _ = writeln!(
        o,
        "\nspecification  {} ({} semantics)",
        problem_kind(c),
        s.semantics.name()
    );
    // Overlapping boxes of a union are counted once per point.
    let safe_points = union_count(&c.safe);
    match &s.safe {
        Some(boxes) => {
            let parts: Vec<String> = boxes.iter().map(|b| interval_box(&b.lo, &b.hi)).collect();
            let _ = writeln!(o, "  safe     {}", parts.join(" ∪ "));
        }
        None if c.margins.is_some() => {
            let _ = writeln!(o, "  safe     the domain (shrunk by ε + δ for synthesis)");
        }
        None => {
            let _ = writeln!(o, "  safe     the domain");
        }
    }
    let _ = writeln!(o, "           {} lattice points", count(safe_points));
    for b in &s.avoid {
        let _ = writeln!(o, "  avoid    {}", interval_box(&b.lo, &b.hi));
    }
    if let Some(r) = &s.reach {
        let parts: Vec<String> = r.iter().map(|b| interval_box(&b.lo, &b.hi)).collect();
        let _ = writeln!(o, "  {:<8} {}", s.problem.keyword(), parts.join(" ∪ "));
    }
    if let Some(m) = &c.margins {
        let _ = writeln!(
            o,
            "  meaning  `guarantee plant`: the plant respects these boxes as written at every time;\n           synthesised on the safe boxes (or the domain) shrunk and the avoid boxes inflated by\n           ε + δ = {} (δ = {}: the excursion within a period from the written safe boxes ⊕ ε;\n           the δ below, from the synthesised safe set, is at most this){}",
            bound(m.margin, 6, Toward::Up),
            bound(m.delta, 6, Toward::Up),
            match &s.reach {
                None => String::new(),
                Some(r) => format!(
                    ", the target{} shrunk by {}",
                    if r.len() > 1 { "s" } else { "" },
                    bound(m.target_margin, 6, Toward::Up)
                ),
            }
        );
    }
    let g = guarantees(c);
    let _ = writeln!(
        o,
        "  guaranteed for the plant at every sampling instant t = k·τs (within ε = {} of the\n  symbolic state):",
        // The user's ε as written; a derived one rounded up (the promise must stay true).
        if s.precision.epsilon.is_some() {
            num(c.epsilon)
        } else {
            bound(c.epsilon, 6, Toward::Up)
        }
    );
    sets(&mut o, &g.stays_in, &g.avoids, "2ε");
    if let Some(r) = &g.reaches {
        for (lo, hi) in r {
            let line = target_promise(s.problem).replace("{}", &outward_box(lo, hi));
            let _ = writeln!(o, "    {line}");
        }
    }
    let b = &g.between;
    if b.excursion.is_finite() {
        let _ = writeln!(
            o,
            "  guaranteed at every time (the plant moves at most δ = {} within a period):",
            bound(b.excursion, 6, Toward::Up)
        );
        sets(&mut o, &b.stays_in, &b.avoids, "2(ε + δ)");
    } else {
        let _ = writeln!(
            o,
            "  between sampling instants nothing is guaranteed (the excursion could not be bounded)"
        );
    }
    o
}

/// The "stays in" and "avoids" lines of one set of guarantees; `thin` names the width below
/// which an avoid box guarantees nothing.
fn sets(
    o: &mut String,
    stays_in: &[(Vec<f64>, Vec<f64>)],
    avoids: &[Option<(Vec<f64>, Vec<f64>)>],
    thin: &str,
) {
    for (lo, hi) in stays_in {
        let _ = writeln!(o, "    stays in  {}", outward_box(lo, hi));
    }
    for a in avoids {
        match a {
            Some((lo, hi)) => {
                let _ = writeln!(o, "    avoids    {}", inward_box(lo, hi));
            }
            None => {
                let _ = writeln!(
                    o,
                    "    avoids    nothing of an avoid box thinner than {thin} (warning)"
                );
            }
        }
    }
}

/// Number of lattice points in a union of index boxes, by inclusion–exclusion over the
/// (few) boxes.
fn union_count(boxes: &[IndexBox]) -> u128 {
    let k = boxes.len().min(16);
    let mut total: i128 = 0;
    for mask in 1u32..(1 << k) {
        let mut inter: Option<IndexBox> = None;
        for (i, b) in boxes.iter().enumerate().take(k) {
            if mask & (1 << i) != 0 {
                inter = Some(match inter {
                    None => b.clone(),
                    Some(x) => x.intersect(b),
                });
            }
        }
        let c = inter.map_or(0, |b| b.count()) as i128;
        total += if mask.count_ones() % 2 == 1 { c } else { -c };
    }
    total as u128
}

/// The certificate as a spec snippet, every number to full precision (`{:?}` of f64 round-trips
/// exactly), so pasting it into the spec reproduces this check bit for bit.
pub fn certificate_snippet(c: &Certified) -> String {
    let full = |m: &nalgebra::DMatrix<f64>| {
        let rows: Vec<String> = (0..m.nrows())
            .map(|i| {
                let r: Vec<String> = (0..m.ncols()).map(|j| format!("{:?}", m[(i, j)])).collect();
                format!("[{}]", r.join(", "))
            })
            .collect();
        format!("[{}]", rows.join(", "))
    };
    if c.matrices.len() == 1 {
        format!(
            "lyapunov common quadratic {{ M = {} }}\n",
            full(&c.matrices[0].m)
        )
    } else {
        let mut o = String::from("lyapunov multiple quadratic {\n");
        for (p, m) in c.matrices.iter().enumerate() {
            let _ = writeln!(o, "  M[{}] = {}", c.system.modes[p].name, full(&m.m));
        }
        o.push_str("}\n");
        o
    }
}

fn superscript(n: usize) -> String {
    const D: [char; 10] = ['⁰', '¹', '²', '³', '⁴', '⁵', '⁶', '⁷', '⁸', '⁹'];
    n.to_string()
        .chars()
        .map(|c| D[c.to_digit(10).unwrap_or(0) as usize])
        .collect()
}

/// The JSON report of `swc check --json` (docs/check-json.md).
pub fn json(c: &Certified) -> Value {
    json_with(c, &plan(c))
}

/// [`json`] for the abstraction and estimate of `plan`.
pub fn json_with(c: &Certified, plan: &crate::driver::Plan) -> Value {
    let s = &c.system;
    let g = guarantees(c);
    let search = c.found.as_ref().map(|f| {
        json!({
            "solves": f.solves,
            "no_common": f.no_common,
            "objective": f.objective.name(),
            "best_value": f.value,
            "common_chosen": f.common_chosen,
            "seconds": f.seconds,
            "kappa_target": f.kappa_target,
            "mu_target": f.mu_squared_target.sqrt(),
            "polytope": f.polytope.as_ref().map(|p| json!({
                "lo": p.region.iter().map(|r| r.0).collect::<Vec<_>>(),
                "hi": p.region.iter().map(|r| r.1).collect::<Vec<_>>(),
                "epsilon": p.epsilon,
                "rounds": p.rounds,
                "kept": p.kept,
                "modes": p.modes.iter().map(|(m, kind, matrices, cells)| json!({
                    "mode": s.modes[*m].name,
                    "kind": kind.name(),
                    "matrices": matrices,
                    "cells": cells,
                })).collect::<Vec<_>>(),
            })),
        })
    });
    let region = c.region.as_ref().map(|r| {
        json!({
            "lo": r.region.iter().map(|i| i.lo()).collect::<Vec<_>>(),
            "hi": r.region.iter().map(|i| i.hi()).collect::<Vec<_>>(),
            "bound": if r.tube.is_some() { "tubes" } else { "speed" },
            "tube_lo": r.tube.as_ref().map(|t| t.iter().map(|i| i.lo()).collect::<Vec<_>>()),
            "tube_hi": r.tube.as_ref().map(|t| t.iter().map(|i| i.hi()).collect::<Vec<_>>()),
            "epsilon": r.epsilon,
            "settling": r.settling.iter().map(|s| json!({
                "guess": s.guess,
                "lo": s.region.iter().map(|i| i.lo()).collect::<Vec<_>>(),
                "hi": s.region.iter().map(|i| i.hi()).collect::<Vec<_>>(),
                "kappa": s.kappa,
                "needed": s.needed,
            })).collect::<Vec<_>>(),
            "modes": c.modes.iter().enumerate().filter_map(|(p, m)| m.nonlinear().map(|nl| json!({
                "mode": s.modes[p].name,
                "kappa": m.kappa,
                "boxes": nl.proof.boxes,
                "boxes_evaluated": nl.proof.evaluated,
                "kappa_estimate": nl.proof.kappa_estimate,
                "worst_box_lo": nl.proof.worst.iter().map(|i| i.lo()).collect::<Vec<_>>(),
                "worst_box_hi": nl.proof.worst.iter().map(|i| i.hi()).collect::<Vec<_>>(),
                "taylor_degree": nl.flow.order,
                "steps": nl.flow.steps,
                "post_error": nl.post_error,
                "speed": nl.speed,
            }))).collect::<Vec<_>>(),
        })
    });
    let mut report = json!({
        "system": s.name,
        "states": s.states.iter().map(|v| v.name.clone()).collect::<Vec<_>>(),
        "dimension": s.dimension(),
        "modes": s.modes.len(),
        "mode_names": s.modes.iter().map(|m| m.name.clone()).collect::<Vec<_>>(),
        "theorem": c.theorem.number(),
        "certificate": if c.matrices.len() == 1 { "common" } else { "multiple" },
        "kappa": c.kappa,
        "kappa_computed": c.kappa_computed,
        "kappa_per_mode": c.modes.iter().map(|m| m.kappa).collect::<Vec<_>>(),
        "alpha_lower": c.alpha_lower,
        "alpha_upper": c.alpha_upper,
        "gamma": c.gamma,
        "mu": c.mu,
        "tau_s": c.tau_s,
        "tau_d": c.tau_d,
        "dwell_steps": c.dwell_steps,
        "dwell_bound": c.dwell_bound,
        "eta": c.eta,
        "epsilon": c.epsilon,
        "epsilon_search": c.epsilon_search.as_ref().map(|e| json!({
            "kept": e.kept,
            "at_largest": e.at_largest,
            "tried": e.tried.iter().map(|t| match &t.outcome {
                Ok((eta, points)) => json!({
                    "epsilon": t.epsilon,
                    "eta": eta,
                    "lattice_points": if *points == u128::MAX { None } else { Some(*points as u64) },
                }),
                Err(code) => json!({"epsilon": t.epsilon, "refused": code}),
            }).collect::<Vec<_>>(),
        })),
        "eta_given": c.eta_given,
        "epsilon_given": c.epsilon_given,
        "eps_over_eta": 1.0 / c.factor,
        "flow_error": c.flow_error,
        "flow_error_bound": c.flow_error,
        "mode_kinds": c.modes.iter().map(|m| if m.affine().is_some() { "affine" } else { "nonlinear" }).collect::<Vec<_>>(),
        "region": region,
        "lattice_spacing": c.lattice.spacing,
        "lattice_index_lo": c.lattice.lo,
        "lattice_index_hi": c.lattice.hi,
        "lattice_shape": c.lattice.shape(),
        "lattice_points": c.lattice_points as u64,
        "symbolic_states": c.symbolic_states as u64,
        "memory_estimate_bytes": plan.estimate as u64,
        "abstraction": if plan.implicit { "implicit" } else { "stored" },
        "specification": problem_kind(c),
        "certificate_search": search,
        "semantics": s.semantics.name(),
        "guaranteed": g.json_at_instants(),
        "guaranteed_between_samples": g.json_between(),
    });
    // Apart: one more key would pass `json!`'s recursion limit.
    report["robust"] = c
        .robust
        .as_ref()
        .map_or(serde_json::Value::Null, |r| robust_json(s, r));
    report["guarantee"] = json!(s.guarantee.name());
    report["margins"] = c
        .margins
        .as_ref()
        .map_or(serde_json::Value::Null, margins_json);
    report
}

/// The disturbance and measurement-error terms (issue 30; docs/theory.md, "Disturbances and
/// measurement errors").
fn robust_section(o: &mut String, s: &crate::model::System, r: &crate::certify::robust::Robust) {
    let _ = writeln!(o, "\ndisturbance and measurement error");
    if r.effect.iter().any(Option::is_some) {
        let _ = writeln!(
            o,
            "  ẋ = f_p(x) + w(t); d_p bounds its effect on V over one period (crude: (1 − e^{{−κ_p τs}})/κ_p · sup ‖w‖_M)"
        );
    }
    let boxed = |lo: &[f64], hi: &[f64]| {
        lo.iter()
            .zip(hi)
            .map(|(l, h)| format!("[{}, {}]", num(*l), num(*h)))
            .collect::<Vec<_>>()
            .join(" × ")
    };
    for (p, m) in s.modes.iter().enumerate() {
        let (Some(w), Some(d)) = (&m.disturbance, r.effect[p]) else {
            continue;
        };
        let _ = writeln!(
            o,
            "  mode {:<5} w ∈ {}   d_{} = {} (crude bound {})",
            m.name,
            boxed(&w.lo, &w.hi),
            m.name,
            bound(d, 6, Toward::Up),
            bound(r.crude[p].unwrap_or(f64::INFINITY), 6, Toward::Up),
        );
    }
    if r.effect.iter().any(Option::is_some) {
        let _ = writeln!(
            o,
            "  d = max d_p = {}{}; its share, d/γ = {}, is {}",
            bound(r.effect_max, 6, Toward::Up),
            if r.effect_max > 0.0 {
                format!(" (mode {})", s.modes[r.effect_mode].name)
            } else {
                String::new()
            },
            bound(r.shifts.0, 6, Toward::Up),
            match (s.precision.eta.is_some(), s.precision.epsilon.is_some()) {
                (true, true) => "within the room ε leaves beside this η (both given)",
                (true, false) => "added to what ε must cover (η given)",
                _ => "taken from η's room (ε given)",
            }
        );
        // Exact for affine modes (d scales with the box); with a disturbed nonlinear mode R
        // grows with the box too and κ on it may fall: then an estimate, said so.
        let estimate = if r.scale_exact {
            ""
        } else {
            " (an estimate: κ and R held as proven here; a check at that size decides)"
        };
        if let Some(k) = r.largest_scale_at_eta {
            let _ = writeln!(
                o,
                "  largest disturbance at this ε and η: {}× the boxes written (scaled about 0){}{estimate}",
                bound(k, 4, Toward::Down),
                if s.precision.epsilon.is_none() {
                    ", by construction: ε was derived for them"
                } else {
                    ""
                }
            );
        }
        if let Some(k) = r.largest_scale {
            let _ = writeln!(
                o,
                "  largest disturbance at this ε: below {}× the boxes written, with η → 0{estimate}",
                bound(k, 4, Toward::Down)
            );
        }
    }
    if let Some(z) = &s.measurement {
        let _ = writeln!(
            o,
            "  measurement error |x̂_i − x_i| ≤ [{}], ‖z‖ = {}: the initial symbolic state is the lattice point nearest x̂₀",
            z.z.iter().map(|v| num(*v)).collect::<Vec<_>>().join(", "),
            bound(r.measurement, 6, Toward::Up)
        );
        if let Some(k) = r.largest_measurement_scale_at_eta {
            let _ = writeln!(
                o,
                "  largest measurement error at this ε and η: {}× the bounds written",
                bound(k, 4, Toward::Down)
            );
        }
        if let Some(k) = r.largest_measurement_scale {
            let _ = writeln!(
                o,
                "  largest measurement error at this ε: below {}× the bounds written, with η → 0",
                bound(k, 4, Toward::Down)
            );
        }
    }
}

/// The `robust` object of `check --json`: the disturbance and measurement-error terms.
fn robust_json(s: &crate::model::System, r: &crate::certify::robust::Robust) -> serde_json::Value {
    json!({
        "disturbance": s.modes.iter().map(|m| m.disturbance.as_ref().map(|w| json!({"lo": w.lo, "hi": w.hi}))).collect::<Vec<_>>(),
        "effect_per_mode": r.effect,
        "crude_effect_per_mode": r.crude,
        "effect": r.effect_max,
        "effect_over_gamma": r.shifts.0,
        "measurement_error": s.measurement.as_ref().map(|z| z.z.clone()),
        "measurement_radius": r.measurement,
        "factor_step": r.conditions.factors.0,
        "factor_initial": r.conditions.factors.1,
        "largest_disturbance_scale": r.largest_scale,
        "largest_measurement_scale": r.largest_measurement_scale,
        "largest_disturbance_scale_at_eta": r.largest_scale_at_eta,
        "largest_measurement_scale_at_eta": r.largest_measurement_scale_at_eta,
        "largest_scale_exact": r.scale_exact,
    })
}

/// The `margins` object of `check --json` (`guarantee plant`): δ, ε + δ, the targets' margin
/// and the boxes synthesis ran on.
fn margins_json(m: &crate::certify::sets::Margins) -> serde_json::Value {
    let boxes = |v: &[crate::model::BoxSet]| {
        v.iter()
            .map(|b| json!({"lo": b.lo, "hi": b.hi}))
            .collect::<Vec<_>>()
    };
    json!({
        "delta": m.delta,
        "margin": m.margin,
        "target_margin": m.target_margin,
        "safe": boxes(&m.safe),
        "avoid": boxes(&m.avoid),
        "reach": m.reach.as_deref().map(boxes),
    })
}
