//! Between sampling instants: the proven excursion bound δ of one period
//! (`certify::excursion`, where it lives so that `guarantee plant` can synthesise with it),
//! for a certified system: what `report` states between sampling instants and `simulate`
//! checks at dense points.

use crate::certify::Certified;

/// An upper bound on ‖x(t) − x(0)‖₂ over t ∈ [0, τs], every mode, and every start x(0) in the
/// box [lo, hi], the disturbance included ([`crate::certify::excursion::per_period`]).
pub fn per_period(c: &Certified, lo: &[f64], hi: &[f64]) -> f64 {
    crate::certify::excursion::per_period(&c.modes, &c.matrices, c.tau_s, c.robust.as_ref(), lo, hi)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The bound holds on sampled trajectories of the paper's examples, and is not absurdly
    /// loose (within a factor of 3 of the largest sampled excursion of the boost converter).
    #[test]
    fn bounds_sampled_excursions() {
        for (spec, factor) in [("boost_coarse.sw", 3.0), ("dwell.sw", 3.0)] {
            let text =
                std::fs::read_to_string(format!("{}/specs/{spec}", env!("CARGO_MANIFEST_DIR")))
                    .unwrap();
            let c = crate::driver::check(&text).unwrap();
            let d = &c.system.domain;
            let bound = per_period(&c, &d.lo, &d.hi);
            let mut seen: f64 = 0.0;
            for m in &c.modes {
                let (a, b, _) = m.affine().unwrap();
                let sub = crate::numerics::flow::affine_flow(a, b, c.tau_s / 50.0);
                for k in 0..=20 {
                    for l in 0..=20 {
                        let x0 = [
                            d.lo[0] + (d.hi[0] - d.lo[0]) * k as f64 / 20.0,
                            d.lo[1] + (d.hi[1] - d.lo[1]) * l as f64 / 20.0,
                        ];
                        let mut x = x0.to_vec();
                        for _ in 0..50 {
                            x = sub.apply(&x).iter().copied().collect();
                            let dist = ((x[0] - x0[0]).powi(2) + (x[1] - x0[1]).powi(2)).sqrt();
                            assert!(dist <= bound, "{spec}: {dist} > {bound}");
                            seen = seen.max(dist);
                        }
                    }
                }
            }
            assert!(bound < factor * seen, "{spec}: bound {bound}, seen {seen}");
        }
    }
}

#[cfg(test)]
mod tight {
    use super::*;

    /// xorshift64*.
    struct Rng(u64);
    impl Rng {
        fn next(&mut self) -> f64 {
            self.0 ^= self.0 >> 12;
            self.0 ^= self.0 << 25;
            self.0 ^= self.0 >> 27;
            (self.0.wrapping_mul(0x2545_f491_4f6c_dd1d) >> 11) as f64 / (1u64 << 53) as f64
        }
    }

    /// Random 3- and 4-D affine specs (A = −κI + a skew part + a small symmetric one, so that
    /// M = I certifies it; b random; τs from 0.1 to 1): δ against the largest excursion sampled
    /// from every vertex of the domain ⊕ ε and 64 interior points, on 400 instants of the
    /// period (the exact flow). δ must bound every sample, and (issue 30, item 6) be tight:
    /// within 5 % of the sampled supremum (attained at a vertex; measured: at most 1.7 %).
    #[test]
    fn delta_is_tight_on_random_affine_specs() {
        let mut rng = Rng(0x5eed_0001);
        let mut worst_ratio: f64 = 1.0;
        for case in 0..24 {
            let n = 3 + case % 2;
            let mut modes = String::new();
            for p in 0..2 {
                let mut a = vec![vec![0.0; n]; n];
                for i in 0..n {
                    for j in 0..i {
                        let w = 4.0 * (rng.next() - 0.5);
                        a[i][j] = w;
                        a[j][i] = -w;
                    }
                }
                for (i, row) in a.iter_mut().enumerate() {
                    row[i] = -0.2 - rng.next();
                }
                let b: Vec<f64> = (0..n).map(|_| 4.0 * (rng.next() - 0.5)).collect();
                let rows: Vec<String> = a
                    .iter()
                    .map(|r| {
                        format!(
                            "[{}]",
                            r.iter()
                                .map(|v| format!("{v:e}"))
                                .collect::<Vec<_>>()
                                .join(", ")
                        )
                    })
                    .collect();
                modes += &format!(
                    "mode m{p} {{ A = [{}]; b = [{}] }}\n",
                    rows.join(", "),
                    b.iter()
                        .map(|v| format!("{v:e}"))
                        .collect::<Vec<_>>()
                        .join(", ")
                );
            }
            let tau = 0.1 + 0.9 * rng.next();
            let names: Vec<String> = (0..n).map(|i| format!("x{i}")).collect();
            let eye: Vec<String> = (0..n)
                .map(|i| {
                    format!(
                        "[{}]",
                        (0..n)
                            .map(|j| if i == j { "1" } else { "0" })
                            .collect::<Vec<_>>()
                            .join(", ")
                    )
                })
                .collect();
            let domain = vec!["[-1, 1]"; n].join(" x ");
            let text = format!(
                "state {}\n{modes}lyapunov common quadratic {{ M = [{}] }}\nsampling {tau}\nprecision eta = 0.2\ndomain {domain}\n",
                names.join(", "),
                eye.join(", ")
            );
            let c = crate::driver::check(&text).unwrap_or_else(|e| panic!("{text}\n{e:?}"));
            let g = crate::closed_loop::guarantee::guarantees(&c);
            let (lo, hi) = &g.stays_in[0];
            let delta = per_period(&c, lo, hi);
            let mut seen: f64 = 0.0;
            let mut starts: Vec<Vec<f64>> = (0u32..1 << n)
                .map(|k| {
                    (0..n)
                        .map(|j| if k >> j & 1 == 1 { hi[j] } else { lo[j] })
                        .collect()
                })
                .collect();
            for _ in 0..64 {
                starts.push(
                    (0..n)
                        .map(|j| lo[j] + rng.next() * (hi[j] - lo[j]))
                        .collect(),
                );
            }
            for m in &c.modes {
                let (a, b, _) = m.affine().unwrap();
                let sub = crate::numerics::flow::affine_flow(a, b, c.tau_s / 400.0);
                for x0 in &starts {
                    let mut x = x0.clone();
                    for _ in 0..400 {
                        x = sub.apply(&x).iter().copied().collect();
                        let d = x
                            .iter()
                            .zip(x0)
                            .map(|(u, v)| (u - v).powi(2))
                            .sum::<f64>()
                            .sqrt();
                        assert!(d <= delta, "case {case}: {d} > {delta}");
                        seen = seen.max(d);
                    }
                }
            }
            worst_ratio = worst_ratio.max(delta / seen);
            eprintln!(
                "case {case} (n = {n}, τs = {tau:.3}): δ {delta:.4}, sampled {seen:.4}, ratio {:.3}",
                delta / seen
            );
        }
        assert!(
            worst_ratio <= 1.05,
            "δ up to {worst_ratio}× the sampled excursion"
        );
    }
}
