//! The disturbed plant of the closed loop (issue 30): what `swc simulate --disturbance
//! random|worst|zero --noise random|zero --seed N` subjects the plant and the measurements to.
//! A mode with a `disturbance` box flows piece by piece (16 pieces a period at least, a multiple
//! of the dense points) with w constant on each piece: exactly for an affine mode
//! (x ← e^{A s}x + Γ_s(b + w), Γ_s = ∫₀^s e^{Aσ}dσ), by the reference integrator with f + w for a
//! nonlinear one. w is drawn uniformly from the box, or is the vertex that pushes the plant away
//! from the symbolic state's undisturbed flow fastest in the certificate's norm.

use crate::certify::Certified;

/// The disturbance the closed loop's plant is subjected to (issue 30), in each mode that has a
/// `disturbance` box W_p, piecewise constant over pieces of the period.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Disturbance {
    /// w = 0: the nominal plant.
    #[default]
    Zero,
    /// w drawn uniformly from W_p on every piece.
    Random,
    /// Bang-bang: on every piece the vertex of W_p that pushes the plant away from the
    /// undisturbed trajectory of the symbolic state fastest in the certificate's norm
    /// (maximising (x − y)ᵀM_p w, y the flow from q without disturbance).
    Worst,
}

/// What perturbs the closed loop beyond the nominal model: the disturbance, measurement noise
/// (x̂ = x + ζ, ζ uniform in the spec's `measurement error` box at every sample; the controller
/// sees only x̂), and the seed of both.
#[derive(Clone, Copy, Debug, Default)]
pub struct Perturbation {
    pub disturbance: Disturbance,
    pub noise: bool,
    pub seed: u64,
}

/// Pieces of a period over which a disturbance is constant (at least; a multiple of the dense
/// points).
const DISTURBANCE_PIECES: usize = 16;

/// splitmix64: the closed loop's deterministic random numbers.
pub(crate) struct SplitMix(pub(crate) u64);

impl SplitMix {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    /// Uniform in [lo, hi].
    pub(crate) fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        let u = (self.next() >> 11) as f64 / (1u64 << 53) as f64;
        (lo + (hi - lo) * u).clamp(lo, hi)
    }
}

/// The disturbed plant of an affine mode over one period, piece by piece:
/// x ← e^{A s}x + Γ_s(b + w), Γ_s = ∫₀^s e^{Aσ}dσ.
pub(crate) struct DisturbedPlant {
    kind: Disturbance,
    /// Per mode: e^{A s}, Γ_s, b, W's corners and M_p (modes without a disturbance: `None`).
    modes: Vec<Option<DisturbedMode>>,
    /// Pieces per dense point, and a piece's length.
    per_point: usize,
    piece: f64,
}

struct DisturbedMode {
    /// An affine mode's e^{A s}, Γ_s and b; `None` for a nonlinear one, whose pieces the
    /// reference integrator takes with f + w.
    affine: Option<(
        nalgebra::DMatrix<f64>,
        nalgebra::DMatrix<f64>,
        nalgebra::DVector<f64>,
    )>,
    lo: Vec<f64>,
    hi: Vec<f64>,
    m: nalgebra::DMatrix<f64>,
}

impl DisturbedPlant {
    pub(crate) fn new(c: &Certified, kind: Disturbance, substeps: usize) -> Option<DisturbedPlant> {
        if kind == Disturbance::Zero {
            return None;
        }
        let per_point = DISTURBANCE_PIECES.div_ceil(substeps);
        let s = c.tau_s / (substeps * per_point) as f64;
        let modes: Vec<Option<DisturbedMode>> = c
            .modes
            .iter()
            .zip(&c.system.modes)
            .enumerate()
            .map(|(p, (m, spec))| {
                let w = spec.disturbance.as_ref()?;
                let affine = m.affine().map(|(a, b, _)| {
                    let (phi, gamma) = crate::numerics::flow::input_flow(a, s);
                    (phi, gamma, b.clone())
                });
                Some(DisturbedMode {
                    affine,
                    lo: w.lo.clone(),
                    hi: w.hi.clone(),
                    m: c.matrices[if c.matrices.len() == 1 { 0 } else { p }]
                        .m
                        .clone(),
                })
            })
            .collect();
        modes.iter().any(Option::is_some).then_some(DisturbedPlant {
            kind,
            modes,
            per_point,
            piece: s,
        })
    }

    /// Whether mode `p` has a disturbance in this run.
    pub(crate) fn disturbs(&self, p: usize) -> bool {
        self.modes[p].is_some()
    }

    /// One period in mode `p` from x (the symbolic state's point q for the worst case): the
    /// state after τs and the states at the dense points inside the period; `None` if the mode
    /// has no disturbance.
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn period(
        &self,
        c: &Certified,
        p: usize,
        x: &[f64],
        q: &[f64],
        substeps: usize,
        rng: &mut SplitMix,
    ) -> Option<(Vec<f64>, Vec<Vec<f64>>)> {
        let d = self.modes[p].as_ref()?;
        let mode = &c.modes[p];
        let mut scratch = Vec::new();
        // One piece with the disturbance w constant: exactly for an affine mode, by the
        // reference integrator (10⁻¹² relative, as the undisturbed plant) for a nonlinear one.
        let mut flow =
            |x: &nalgebra::DVector<f64>, w: &nalgebra::DVector<f64>| -> nalgebra::DVector<f64> {
                match &d.affine {
                    Some((phi, gamma, b)) => phi * x + gamma * (b + w),
                    None => {
                        let mut field = |y: &[f64], out: &mut [f64]| {
                            mode.field_into(y, out, &mut scratch);
                            for (o, wi) in out.iter_mut().zip(w.iter()) {
                                *o += wi;
                            }
                        };
                        match crate::numerics::ode::integrate(
                            &mut field,
                            x.as_slice(),
                            self.piece,
                            1e-12,
                        ) {
                            Some((y, _)) => nalgebra::DVector::from_vec(y),
                            None => nalgebra::DVector::from_element(x.len(), f64::NAN),
                        }
                    }
                }
            };
        let n = x.len();
        let mut x = nalgebra::DVector::from_column_slice(x);
        let mut y = nalgebra::DVector::from_column_slice(q);
        let mut points = Vec::with_capacity(substeps.saturating_sub(1));
        let mut w = nalgebra::DVector::zeros(n);
        for piece in 1..=substeps * self.per_point {
            match self.kind {
                Disturbance::Zero => {}
                Disturbance::Random => {
                    for i in 0..n {
                        w[i] = rng.uniform(d.lo[i], d.hi[i]);
                    }
                }
                Disturbance::Worst => {
                    let g = &d.m * (&x - &y);
                    for i in 0..n {
                        w[i] = if g[i] >= 0.0 { d.hi[i] } else { d.lo[i] };
                    }
                }
            }
            x = flow(&x, &w);
            if self.kind == Disturbance::Worst {
                y = flow(&y, &nalgebra::DVector::zeros(n));
            }
            if piece % self.per_point == 0 && piece < substeps * self.per_point {
                points.push(x.iter().copied().collect());
            }
        }
        Some((x.iter().copied().collect(), points))
    }
}
