//! An error-controlled reference integrator: the explicit Runge–Kutta pair of Dormand and Prince
//! (order 5 with an embedded order-4 estimate), adaptive steps. It is what `swc simulate` moves a
//! nonlinear plant with and what `swc verify` recomputes nonlinear posts with — deliberately a
//! different method from the abstraction's Taylor integrator ([`crate::numerics::taylor`]), so that the two
//! check each other. Its accuracy is an estimate (the local error control), not a proof; the
//! proven bound is the abstraction's e.

/// The Dormand–Prince 5(4) tableau (the nodes c_s are not needed: ẋ = f(x) is autonomous).
const A: [[f64; 6]; 7] = [
    [0.0; 6],
    [0.2, 0.0, 0.0, 0.0, 0.0, 0.0],
    [3.0 / 40.0, 9.0 / 40.0, 0.0, 0.0, 0.0, 0.0],
    [44.0 / 45.0, -56.0 / 15.0, 32.0 / 9.0, 0.0, 0.0, 0.0],
    [
        19372.0 / 6561.0,
        -25360.0 / 2187.0,
        64448.0 / 6561.0,
        -212.0 / 729.0,
        0.0,
        0.0,
    ],
    [
        9017.0 / 3168.0,
        -355.0 / 33.0,
        46732.0 / 5247.0,
        49.0 / 176.0,
        -5103.0 / 18656.0,
        0.0,
    ],
    [
        35.0 / 384.0,
        0.0,
        500.0 / 1113.0,
        125.0 / 192.0,
        -2187.0 / 6784.0,
        11.0 / 84.0,
    ],
];
/// The order-5 weights (= the last row of A) and the order-4 ones.
const B5: [f64; 7] = [
    35.0 / 384.0,
    0.0,
    500.0 / 1113.0,
    125.0 / 192.0,
    -2187.0 / 6784.0,
    11.0 / 84.0,
    0.0,
];
const B4: [f64; 7] = [
    5179.0 / 57600.0,
    0.0,
    7571.0 / 16695.0,
    393.0 / 640.0,
    -92097.0 / 339200.0,
    187.0 / 2100.0,
    1.0 / 40.0,
];

/// x(t) from x(0) = `x` for ẋ = `f`(x), with the local error per step kept below
/// `tol`·(1 + |x|) componentwise (`f(y, out)` writes f(y) into `out`), and an estimate of the
/// result's error: the sum over the accepted steps of the embedded estimate
/// max_i |h·(b₅ − b₄)·k|_i, which bounds the order-4 solution's local error and so (with local
/// extrapolation) overestimates the order-5 one's. It ignores how earlier errors grow along the
/// flow (a factor e^{L·t}) and is an estimate, not a bound. `None` if the step size collapses or
/// a value is not finite.
pub fn integrate(
    f: &mut dyn FnMut(&[f64], &mut [f64]),
    x: &[f64],
    t: f64,
    tol: f64,
) -> Option<(Vec<f64>, f64)> {
    if x.is_empty() {
        return Some((Vec::new(), 0.0));
    }
    // A batch of one point: the same steps, operations and estimate.
    let (y, estimates) = integrate_batch(f, x, x.len(), t, tol)?;
    Some((y, estimates[0]))
}

/// [`integrate`] for `count` initial points at once (point b is `xs[b·n .. (b+1)·n]`) with one
/// shared step sequence: a step is taken for all and accepted when every point's error is
/// within `tol` (so each point's steps are no longer than the batch's hardest point needs);
/// `f(ys, out)` evaluates the field at all `count` points. Returns every point's result and,
/// per point, the estimate [`integrate`] describes (its own steps' embedded estimates); `None`
/// if the step size collapses (a value that is not finite anywhere shrinks the step for all:
/// the caller then integrates the points one by one). [`integrate`] is a batch of one. Dispatching each stage once per batch is what this is for: on the
/// pendulum it runs the reference of `verify` in about half the time of one point at a time.
pub fn integrate_batch(
    f: &mut dyn FnMut(&[f64], &mut [f64]),
    xs: &[f64],
    n: usize,
    t: f64,
    tol: f64,
) -> Option<(Vec<f64>, Vec<f64>)> {
    let len = xs.len();
    let count = len / n.max(1);
    let mut estimates = vec![0.0f64; count];
    let mut y = xs.to_vec();
    if t <= 0.0 {
        return Some((y, estimates));
    }
    let mut done = 0.0;
    let mut h = t / 16.0;
    let mut k = vec![0.0; 7 * len];
    let mut tmp = vec![0.0; len];
    let mut local = vec![0.0f64; count];
    let mut steps = 0usize;
    let mut have_k0 = false;
    while done < t {
        steps += 1;
        if steps > 1_000_000 || h <= t * 1e-14 {
            return None;
        }
        let last = done + h >= t;
        let h_now = if last { t - done } else { h };
        if !have_k0 {
            f(&y, &mut k[..len]);
            have_k0 = true;
        }
        for s in 1..7 {
            for i in 0..len {
                let mut acc = y[i];
                for j in 0..s {
                    acc += h_now * A[s][j] * k[j * len + i];
                }
                tmp[i] = acc;
            }
            f(&tmp, &mut k[s * len..(s + 1) * len]);
        }
        let mut err: f64 = 0.0;
        for (b, l) in local.iter_mut().enumerate() {
            *l = 0.0;
            for i in b * n..(b + 1) * n {
                let (mut a5, mut a4) = (0.0, 0.0);
                for s in 0..7 {
                    a5 += B5[s] * k[s * len + i];
                    a4 += B4[s] * k[s * len + i];
                }
                let scale = tol * (1.0 + y[i].abs().max(tmp[i].abs()));
                let e = (h_now * (a5 - a4)).abs();
                *l = (*l).max(e);
                err = err.max(e / scale);
            }
        }
        if !err.is_finite() || tmp.iter().any(|v| !v.is_finite()) {
            h /= 4.0;
            if !err.is_finite() && h <= t * 1e-14 {
                return None;
            }
            continue;
        }
        if err <= 1.0 {
            std::mem::swap(&mut y, &mut tmp);
            for (e, l) in estimates.iter_mut().zip(&local) {
                *e += l;
            }
            let (first, rest) = k.split_at_mut(6 * len);
            first[..len].swap_with_slice(&mut rest[..len]);
            done = if last { t } else { done + h_now };
        }
        let factor = if err < 5e-4 {
            4.0
        } else {
            (0.9 * err.powf(-0.2)).clamp(0.2, 4.0)
        };
        h = h_now * factor;
    }
    Some((y, estimates))
}

#[cfg(test)]
mod tests {
    /// A batch of several points gives each point a result as accurate as alone (the shared
    /// steps are no longer than its own would be).
    #[test]
    fn batches_agree_with_single_points() {
        let mut osc = |x: &[f64], out: &mut [f64]| {
            for (o, p) in out.chunks_mut(2).zip(x.chunks(2)) {
                o[0] = p[1];
                o[1] = -p[0].sin();
            }
        };
        let xs = [0.1, 0.2, -1.0, 0.5, 2.0, -2.0, 0.0, 0.0];
        for b in 0..4 {
            let x = &xs[2 * b..2 * b + 2];
            let (one, _) = super::integrate(&mut osc, x, 0.7, 1e-11).unwrap();
            let (all, _) = super::integrate_batch(&mut osc, &xs, 2, 0.7, 1e-11).unwrap();
            for i in 0..2 {
                assert!((all[2 * b + i] - one[i]).abs() <= 1e-10, "{b} {i}");
            }
        }
    }

    use super::*;

    #[test]
    fn matches_closed_forms() {
        // Harmonic oscillator and logistic growth.
        let mut osc = |x: &[f64], out: &mut [f64]| {
            out[0] = x[1];
            out[1] = -x[0];
        };
        let (y, _) = integrate(&mut osc, &[0.0, 1.0], 3.0, 1e-12).unwrap();
        assert!((y[0] - 3f64.sin()).abs() < 1e-10 && (y[1] - 3f64.cos()).abs() < 1e-10);
        let mut logistic = |x: &[f64], out: &mut [f64]| out[0] = x[0] * (1.0 - x[0]);
        let (y, _) = integrate(&mut logistic, &[0.1], 2.0, 1e-12).unwrap();
        let exact = 1.0 / (1.0 + 9.0 * (-2f64).exp());
        assert!((y[0] - exact).abs() < 1e-10, "{} vs {exact}", y[0]);
        // A blow-up in finite time is reported, not returned as a number.
        let mut blow = |x: &[f64], out: &mut [f64]| out[0] = x[0] * x[0];
        assert!(integrate(&mut blow, &[1.0], 2.0, 1e-10).is_none());
    }
}
