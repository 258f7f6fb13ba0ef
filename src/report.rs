//! The `swc check` report: a text page a control engineer reads at a glance, and the same facts
//! as JSON for machines (keys documented in docs/check-json.md). Numbers in text are printed to
//! six significant digits, so golden files do not depend on the last bits of libm.

use crate::certify::{Certified, Theorem};
use crate::lattice::IndexBox;
use serde_json::{Value, json};
use std::fmt::Write;

/// A number for people: six significant digits, no trailing zeros, scientific when tiny or huge.
pub fn num(x: f64) -> String {
    if x.is_nan() {
        return "NaN".into();
    }
    if x.is_infinite() {
        return if x > 0.0 {
            "∞".into()
        } else {
            "−∞".into()
        };
    }
    if x == 0.0 {
        return "0".into();
    }
    let a = x.abs();
    if !(1e-4..1e7).contains(&a) {
        let s = format!("{x:.5e}");
        let (m, e) = s.split_once('e').unwrap_or((&s, "0"));
        let m = trim(m);
        return format!("{m}e{e}");
    }
    let digits = 6 - 1 - a.log10().floor() as i32;
    let s = format!("{:.*}", digits.max(0) as usize, x);
    trim(&s)
}

fn trim(s: &str) -> String {
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s.to_string()
    }
}

/// `x` rounded down to `sig` significant digits (for "use at most …" advice).
pub fn floor_sig(x: f64, sig: i32) -> String {
    round_sig(x, sig, f64::floor)
}

/// `x` rounded up to `sig` significant digits (for "use at least …" advice).
pub fn ceil_sig(x: f64, sig: i32) -> String {
    round_sig(x, sig, f64::ceil)
}

fn round_sig(x: f64, sig: i32, f: fn(f64) -> f64) -> String {
    if !x.is_finite() || x == 0.0 {
        return num(x);
    }
    let e = x.abs().log10().floor() as i32 - sig + 1;
    let scale = 10f64.powi(-e);
    num(f(x * scale) / scale)
}

/// An integer with thin groups: 642 001.
pub fn count(n: u128) -> String {
    let s = n.to_string();
    if s.len() <= 4 {
        return s;
    }
    let mut out = String::new();
    for (i, c) in s.chars().enumerate() {
        if i > 0 && (s.len() - i) % 3 == 0 {
            out.push(' ');
        }
        out.push(c);
    }
    out
}

/// A byte count for people: 17.8 MiB.
pub fn bytes(n: u128) -> String {
    let x = n as f64;
    if x >= (1u64 << 30) as f64 {
        format!("{} GiB", num_short(x / (1u64 << 30) as f64))
    } else if x >= (1u64 << 20) as f64 {
        format!("{} MiB", num_short(x / (1u64 << 20) as f64))
    } else if x >= 1024.0 {
        format!("{} KiB", num_short(x / 1024.0))
    } else {
        format!("{n} B")
    }
}

fn num_short(x: f64) -> String {
    trim(&format!("{x:.1}"))
}

fn vector(v: impl IntoIterator<Item = f64>) -> String {
    let parts: Vec<String> = v.into_iter().map(num).collect();
    format!("[{}]", parts.join(", "))
}

fn matrix(m: &nalgebra::DMatrix<f64>) -> String {
    let rows: Vec<String> = (0..m.nrows())
        .map(|i| vector((0..m.ncols()).map(|j| m[(i, j)])))
        .collect();
    format!("[{}]", rows.join(", "))
}

fn interval_box(lo: &[f64], hi: &[f64]) -> String {
    lo.iter()
        .zip(hi)
        .map(|(l, h)| format!("[{}, {}]", num(*l), num(*h)))
        .collect::<Vec<_>>()
        .join(" × ")
}

/// The coordinates spanned by a box of lattice indices.
fn lattice_box(c: &Certified, b: &IndexBox) -> (Vec<f64>, Vec<f64>) {
    let lo = b.lo.iter().map(|k| c.lattice.coordinate(*k)).collect();
    let hi = b.hi.iter().map(|k| c.lattice.coordinate(*k)).collect();
    (lo, hi)
}

/// The sets the real plant is guaranteed to respect **at every sampling instant** t_k = k·τs:
/// the symbolic state stays in the safe lattice points and out of the avoid ones, and the plant
/// is within ε of it (Thm 4.1/4.2), so it is in the safe points' hull inflated by ε and out of
/// the avoid boxes deflated by ε. Between the instants the theorems say nothing; [`Between`]
/// adds a proven excursion bound δ (docs/theory.md, "Between sampling instants").
pub struct Guarantees {
    pub stays_in: Vec<(Vec<f64>, Vec<f64>)>,
    /// `None` for an avoid box thinner than 2ε: nothing of it is guaranteed avoided.
    pub avoids: Vec<Option<(Vec<f64>, Vec<f64>)>>,
    pub reaches: Option<Vec<(Vec<f64>, Vec<f64>)>>,
    pub between: Between,
}

/// What holds at every time t ≥ 0 (not only at sampling instants): the sets above with ε
/// replaced by ε + δ, δ a proven bound on the plant's excursion within one period from any
/// state it can have at a sampling instant ([`crate::excursion`]).
pub struct Between {
    /// δ (∞ if it could not be bounded).
    pub excursion: f64,
    pub stays_in: Vec<(Vec<f64>, Vec<f64>)>,
    /// `None` for an avoid box thinner than 2(ε + δ).
    pub avoids: Vec<Option<(Vec<f64>, Vec<f64>)>>,
}

fn json_boxes(v: &[(Vec<f64>, Vec<f64>)]) -> Value {
    v.iter()
        .map(|(lo, hi)| json!({"lo": lo, "hi": hi}))
        .collect()
}

fn json_optional_boxes(v: &[Option<(Vec<f64>, Vec<f64>)>]) -> Value {
    v.iter()
        .map(|a| match a {
            Some((lo, hi)) => json!({"lo": lo, "hi": hi}),
            None => Value::Null,
        })
        .collect()
}

impl Guarantees {
    /// The `guaranteed` object of the JSON outputs (docs/check-json.md).
    pub fn json_at_instants(&self) -> Value {
        json!({
            "stays_in": json_boxes(&self.stays_in),
            "avoids": json_optional_boxes(&self.avoids),
            "reaches": self.reaches.as_deref().map(json_boxes),
            "at": "sampling instants",
        })
    }

    /// The `guaranteed_between_samples` object of the JSON outputs.
    pub fn json_between(&self) -> Value {
        let b = &self.between;
        json!({
            "excursion": b.excursion.is_finite().then_some(b.excursion),
            "stays_in": json_boxes(&b.stays_in),
            "avoids": json_optional_boxes(&b.avoids),
        })
    }
}

pub fn guarantees(c: &Certified) -> Guarantees {
    use crate::interval::{next_down, next_up};
    let eps = c.epsilon;
    // Outward rounding of the printed sets: inflated boxes rounded out, deflated ones in.
    let inflate = |(lo, hi): &(Vec<f64>, Vec<f64>), r: f64| {
        (
            lo.iter().map(|x| next_down(x - r)).collect::<Vec<_>>(),
            hi.iter().map(|x| next_up(x + r)).collect::<Vec<_>>(),
        )
    };
    let deflate = |r: f64| -> Vec<Option<(Vec<f64>, Vec<f64>)>> {
        c.system
            .avoid
            .iter()
            .map(|b| {
                let lo: Vec<f64> = b.lo.iter().map(|x| next_up(x + r)).collect();
                let hi: Vec<f64> = b.hi.iter().map(|x| next_down(x - r)).collect();
                lo.iter().zip(&hi).all(|(l, h)| l <= h).then_some((lo, hi))
            })
            .collect()
    };
    let safe_boxes: Vec<(Vec<f64>, Vec<f64>)> = c
        .safe
        .iter()
        .filter(|b| !b.is_empty())
        .map(|b| lattice_box(c, b))
        .collect();
    let stays_in: Vec<_> = safe_boxes.iter().map(|b| inflate(b, eps)).collect();
    let reaches = c.reach.as_ref().map(|r| {
        r.iter()
            .filter(|b| !b.is_empty())
            .map(|b| inflate(&lattice_box(c, b), eps))
            .collect()
    });
    // Per safe box: the excursion from the states the plant can have there at an instant.
    let deltas: Vec<f64> = stays_in
        .iter()
        .map(|(lo, hi)| crate::excursion::per_period(c, lo, hi))
        .collect();
    let excursion = deltas.iter().copied().fold(0.0, f64::max);
    let between = Between {
        excursion,
        stays_in: safe_boxes
            .iter()
            .zip(&deltas)
            .map(|(b, d)| inflate(b, next_up(eps + d)))
            .collect(),
        avoids: deflate(next_up(eps + excursion)),
    };
    Guarantees {
        stays_in,
        avoids: deflate(eps),
        reaches,
        between,
    }
}

fn problem_kind(c: &Certified) -> &'static str {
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
fn box_text(b: &[crate::interval::Interval]) -> String {
    b.iter()
        .map(|i| format!("[{}, {}]", num(i.lo()), num(i.hi())))
        .collect::<Vec<_>>()
        .join(" × ")
}

/// The text report of `swc check`.
pub fn text(c: &Certified) -> String {
    let s = &c.system;
    let mut o = String::new();
    let names: Vec<&str> = s.states.iter().map(|v| v.name.as_str()).collect();
    let nonlinear = c.modes.iter().filter(|m| m.affine().is_none()).count();
    let kinds = if nonlinear == 0 {
        format!("{} affine modes", s.modes.len())
    } else {
        format!(
            "{} affine and {nonlinear} nonlinear modes",
            s.modes.len() - nonlinear
        )
    };
    let _ = writeln!(
        o,
        "system {} — {} state variables ({}), {kinds}",
        s.name,
        s.states.len(),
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
    for (p, m) in c.modes.iter().enumerate() {
        let name = &s.modes[p].name;
        match (m.affine(), m.nonlinear()) {
            (Some((a, b, _)), _) => {
                let _ = writeln!(o, "  mode {name:<4} A = {}", matrix(a));
                let _ = writeln!(o, "            b = {}", vector(b.iter().copied()));
                let _ = writeln!(o, "            κ_{name} = {}", num(m.kappa));
            }
            (None, Some(nl)) => {
                let _ = writeln!(o, "  mode {name:<4} nonlinear");
                let _ = writeln!(
                    o,
                    "            κ_{name} = {}   (proven on R: {}; smallest rate at a box centre {}; worst box {})",
                    num(m.kappa),
                    crate::diag::plural(nl.proof.boxes, "box", "boxes"),
                    num(nl.proof.kappa_estimate),
                    box_text(&nl.proof.worst)
                );
                let _ = writeln!(
                    o,
                    "            flow: Taylor degree {}, {} of {}; e ≤ {} (per step: remainder {}, rounding {})",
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
        let _ = writeln!(
            o,
            "  region R = {}\n            (the domain ⊕ ε ⊕ one period of motion ⊕ a margin: every plant state that matters)",
            box_text(&r.region)
        );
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
    let _ = writeln!(
        o,
        "  ✓ ({cond})  η + e ≤ ε / {} (η + e = {}, ε = {})",
        num(1.0 / c.factor),
        num(c.eta + c.flow_error),
        num(c.epsilon)
    );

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
    let _ = writeln!(o, "  ε/η         {}", num(1.0 / c.factor));
    let given = |g: bool| if g { "given" } else { "derived" };
    let _ = writeln!(o, "  η           {} ({})", num(c.eta), given(c.eta_given));
    let _ = writeln!(
        o,
        "  ε           {} ({})",
        num(c.epsilon),
        if c.epsilon_given {
            "given"
        } else {
            "best for this η"
        }
    );
    if c.eta_given && c.epsilon_given {
        let _ = writeln!(
            o,
            "  best ε      {} (for this η)",
            num((c.eta + c.flow_error) / c.factor)
        );
    }
    let _ = writeln!(
        o,
        "  e           {} (flow error, added to η)",
        num(c.flow_error)
    );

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
                format!("[{}, {}]", num(s.domain.lo[i]), num(s.domain.hi[i])),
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
        "  memory estimate   {} ({} bytes)",
        bytes(c.memory_estimate),
        count(c.memory_estimate)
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
    let g = guarantees(c);
    let _ = writeln!(
        o,
        "  guaranteed for the plant at every sampling instant t = k·τs (within ε = {} of the\n  symbolic state):",
        num(c.epsilon)
    );
    sets(&mut o, &g.stays_in, &g.avoids, "2ε");
    if let Some(r) = &g.reaches {
        for (lo, hi) in r {
            let line = target_promise(s.problem).replace("{}", &interval_box(lo, hi));
            let _ = writeln!(o, "    {line}");
        }
    }
    let b = &g.between;
    if b.excursion.is_finite() {
        let _ = writeln!(
            o,
            "  guaranteed at every time (the plant moves at most δ = {} within a period):",
            num(b.excursion)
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
        let _ = writeln!(o, "    stays in  {}", interval_box(lo, hi));
    }
    for a in avoids {
        match a {
            Some((lo, hi)) => {
                let _ = writeln!(o, "    avoids    {}", interval_box(lo, hi));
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
        })
    });
    let region = c.region.as_ref().map(|r| {
        json!({
            "lo": r.region.iter().map(|i| i.lo()).collect::<Vec<_>>(),
            "hi": r.region.iter().map(|i| i.hi()).collect::<Vec<_>>(),
            "epsilon": r.epsilon,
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
    json!({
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
        "memory_estimate_bytes": c.memory_estimate as u64,
        "specification": problem_kind(c),
        "certificate_search": search,
        "semantics": s.semantics.name(),
        "guaranteed": g.json_at_instants(),
        "guaranteed_between_samples": g.json_between(),
    })
}

/// One line per allowed-mode set with its count of winning states, the counts in one column
/// (16 wide, wider for long mode names).
fn breakdown_lines(o: &mut String, breakdown: &[(Vec<u8>, usize)], names: &[String]) {
    let labels: Vec<String> = breakdown
        .iter()
        .map(|(mask, _)| mode_set(mask, names))
        .collect();
    let width = labels
        .iter()
        .map(|l| l.chars().count() + 1)
        .fold(16, usize::max);
    for (label, (_, k)) in labels.iter().zip(breakdown) {
        let pad = width - label.chars().count();
        let _ = writeln!(o, "    {label}{}{}", " ".repeat(pad), count(*k as u128));
    }
}

/// "mode 1 only", "both", "modes 1, 3": the words for one allowed-mode set.
pub fn mode_set(mask: &[u8], names: &[String]) -> String {
    let chosen: Vec<&str> = (0..names.len())
        .filter(|&p| mask[p / 8] & (1 << (p % 8)) != 0)
        .map(|p| names[p].as_str())
        .collect();
    match chosen.len() {
        1 => format!("mode {} only", chosen[0]),
        k if k == names.len() && k == 2 => "both".to_string(),
        k if k == names.len() => format!("all {k}"),
        _ => format!("modes {}", chosen.join(", ")),
    }
}

/// The text summary of `swc synth`.
pub fn synth_text(s: &crate::driver::Synthesis, output: &str) -> String {
    let c = &s.controller;
    let mut o = String::new();
    let states = c.states();
    let breakdown = crate::synthesis::breakdown(c);
    let winning: usize = breakdown.iter().map(|(_, k)| k).sum();
    let _ = writeln!(
        o,
        "swc synth: {} ({}, {} semantics, Thm {}) → {output}",
        c.system,
        c.problem.name(),
        s.semantics.name(),
        s.certified.theorem.number()
    );
    let _ = writeln!(o, "  lattice points    {}", count(c.points() as u128));
    match c.dwell_steps {
        Some(n) => {
            let _ = writeln!(
                o,
                "  symbolic states   {} (points × {} modes × N = {n})",
                count(states as u128),
                c.modes()
            );
        }
        None => {
            let _ = writeln!(o, "  symbolic states   {}", count(states as u128));
        }
    }
    let _ = writeln!(
        o,
        "  transitions       {} (lattice abstraction, {} for the graph)",
        count(s.transitions as u128),
        bytes(s.graph_bytes as u128)
    );
    let _ = writeln!(
        o,
        "  winning states    {} ({:.2} %)",
        count(winning as u128),
        100.0 * winning as f64 / states.max(1) as f64
    );
    breakdown_lines(&mut o, &breakdown, &c.mode_names);
    if let Some(steps) = &c.steps {
        let max = steps
            .iter()
            .filter(|&&k| k != crate::controller::UNREACHABLE)
            .max()
            .copied();
        let _ = match (max, c.problem) {
            (None, _) => Ok(()),
            (Some(max), crate::controller::Problem::ReachStay) => writeln!(
                o,
                "  steps to stay     at most {max} (into the target's invariant part, {} states)",
                count(steps.iter().filter(|&&k| k == 0).count() as u128)
            ),
            (Some(max), crate::controller::Problem::Recurrence) => writeln!(
                o,
                "  steps to visit    at most {max} (between visits at most {})",
                max + 1
            ),
            (Some(max), _) => writeln!(o, "  steps to target   at most {max}"),
        };
    }
    let stages: Vec<String> = s
        .stage_seconds
        .iter()
        .map(|(name, t)| format!("{name} {}", seconds(*t)))
        .collect();
    let _ = writeln!(o, "  time              {}", stages.join(", "));
    o
}

fn seconds(t: f64) -> String {
    if t < 1.0 {
        format!("{:.1} ms", t * 1000.0)
    } else {
        format!("{t:.2} s")
    }
}

/// The JSON summary of `swc synth --json`: the keys of `check --json` and the synthesis ones.
pub fn synth_json(s: &crate::driver::Synthesis, output: &str) -> Value {
    let c = &s.controller;
    let mut v = json(&s.certified);
    v["semantics"] = s.semantics.name().into();
    v["output"] = output.into();
    v["transitions"] = (s.transitions as u64).into();
    v["graph_bytes"] = (s.graph_bytes as u64).into();
    v["winning_states"] = (c.winning_states() as u64).into();
    v["allowed_modes"] = crate::synthesis::breakdown(c)
        .into_iter()
        .map(|(mask, k)| {
            let modes: Vec<&str> = (0..c.modes())
                .filter(|&p| mask[p / 8] & (1 << (p % 8)) != 0)
                .map(|p| c.mode_names[p].as_str())
                .collect();
            json!({"modes": modes, "states": k})
        })
        .collect::<Vec<_>>()
        .into();
    let mut stages = serde_json::Map::new();
    for (name, t) in &s.stage_seconds {
        stages.insert((*name).into(), (*t).into());
    }
    v["stage_seconds"] = stages.into();
    v
}

/// `swc info`: the header and counts of a controller file.
pub fn info_text(c: &crate::controller::Controller, path: &str, file_bytes: usize) -> String {
    let mut o = String::new();
    let _ = writeln!(
        o,
        "{path}: swc controller, format version {}",
        crate::emit::bin::version_for(c.problem)
    );
    let _ = writeln!(
        o,
        "  file size        {} ({} bytes)",
        bytes(file_bytes as u128),
        count(file_bytes as u128)
    );
    let _ = writeln!(o, "  spec hash        {:016x}", c.spec_hash);
    let _ = writeln!(o, "  system           {}", c.system);
    let _ = writeln!(o, "  states           {}", c.state_names.join(", "));
    let _ = writeln!(o, "  modes            {}", c.mode_names.join(", "));
    let _ = writeln!(
        o,
        "  problem          {} ({} semantics)",
        c.problem.name(),
        c.semantics.name()
    );
    let _ = writeln!(
        o,
        "  τs, η, ε         {}, {}, {}",
        num(c.tau_s),
        num(c.eta),
        num(c.epsilon)
    );
    let _ = writeln!(o, "  lattice spacing  {}", num(c.spacing));
    let ranges: Vec<String> =
        c.lo.iter()
            .zip(&c.shape)
            .map(|(l, s)| format!("{}..{}", l, l + *s as i64 - 1))
            .collect();
    let _ = writeln!(o, "  index ranges     {}", ranges.join(" × "));
    let shape: Vec<String> = c.shape.iter().map(|s| s.to_string()).collect();
    let _ = writeln!(
        o,
        "  lattice points   {} ({})",
        count(c.points() as u128),
        shape.join(" × ")
    );
    match c.dwell_steps {
        Some(n) => {
            let _ = writeln!(o, "  dwell steps      N = {n}");
        }
        None => {
            let _ = writeln!(o, "  dwell steps      none");
        }
    }
    let _ = writeln!(o, "  symbolic states  {}", count(c.states() as u128));
    let breakdown = crate::synthesis::breakdown(c);
    let winning: usize = breakdown.iter().map(|(_, k)| k).sum();
    let _ = writeln!(o, "  winning states   {}", count(winning as u128));
    breakdown_lines(&mut o, &breakdown, &c.mode_names);
    if let Some(max) = c.steps.as_ref().and_then(|st| {
        st.iter()
            .filter(|&&k| k != crate::controller::UNREACHABLE)
            .max()
    }) {
        let _ = writeln!(
            o,
            "  steps            at most {max} to {}",
            c.problem.goal()
        );
    }
    o
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_read_well() {
        assert_eq!(num(145.1723456), "145.172");
        assert_eq!(num(0.0256633), "0.0256633");
        assert_eq!(num(0.00025), "0.00025");
        assert_eq!(num(2.0), "2");
        assert_eq!(num(-0.5), "-0.5");
        assert_eq!(num(1.767766952966369e-5), "1.76777e-5");
        assert_eq!(num(f64::INFINITY), "∞");
        assert_eq!(count(7_696_008), "7 696 008");
        assert_eq!(count(85), "85");
        assert_eq!(count(1601), "1601");
        assert_eq!(floor_sig(0.000178906, 3), "0.000178");
        assert_eq!(ceil_sig(0.025663, 3), "0.0257");
    }
}
