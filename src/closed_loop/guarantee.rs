//! What is guaranteed for the plant (docs/theory.md, "What is guaranteed for the plant"): the
//! sets it respects at every sampling instant — the safe lattice points' hull inflated by ε, the
//! avoid boxes deflated by ε, the target's hull inflated by ε — and, with the proven excursion
//! bound δ, at every time. `swc check` prints them, `simulate` checks them, the JSON artifacts
//! carry them.

use crate::certify::Certified;
use crate::lattice::IndexBox;
use serde_json::{Value, json};

/// The coordinates spanned by a box of lattice indices.
pub fn lattice_box(c: &Certified, b: &IndexBox) -> (Vec<f64>, Vec<f64>) {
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
/// state it can have at a sampling instant ([`crate::closed_loop::excursion`]).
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
    use crate::numerics::interval::{add_down, add_up};
    let eps = c.epsilon;
    // Directed rounding of the sets: inflated boxes rounded out, deflated ones in (exact when
    // the f64 sum is, so [−1, 1] deflated by 0.5 is [−0.5, 0.5], not one ulp inside it).
    let inflate = |(lo, hi): &(Vec<f64>, Vec<f64>), r: f64| {
        (
            lo.iter().map(|x| add_down(*x, -r)).collect::<Vec<_>>(),
            hi.iter().map(|x| add_up(*x, r)).collect::<Vec<_>>(),
        )
    };
    // The avoid boxes synthesis ran on: as written, or with `guarantee plant` inflated by
    // ε + δ (whose deflation by ε + δ contains the written box).
    let avoid_boxes = c.margins.as_ref().map_or(&c.system.avoid, |m| &m.avoid);
    let deflate = |r: f64| -> Vec<Option<(Vec<f64>, Vec<f64>)>> {
        avoid_boxes
            .iter()
            .map(|b| {
                let lo: Vec<f64> = b.lo.iter().map(|x| add_up(*x, r)).collect();
                let hi: Vec<f64> = b.hi.iter().map(|x| add_down(*x, -r)).collect();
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
    let deltas = c.excursions.get_or_init(|| {
        stays_in
            .iter()
            .map(|(lo, hi)| crate::closed_loop::excursion::per_period(c, lo, hi))
            .collect()
    });
    let excursion = deltas.iter().copied().fold(0.0, f64::max);
    let between = Between {
        excursion,
        stays_in: safe_boxes
            .iter()
            .zip(deltas)
            .map(|(b, d)| inflate(b, add_up(eps, *d)))
            .collect(),
        avoids: deflate(add_up(eps, excursion)),
    };
    Guarantees {
        stays_in,
        avoids: deflate(eps),
        reaches,
        between,
    }
}
