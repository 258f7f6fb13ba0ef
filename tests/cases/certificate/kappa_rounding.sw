// A lightly damped mode (eigenvalues ≈ ±21800i) whose decay rate in this metric is at the
// level of rounding: the floating-point κ_1 was 6.66e-12 > 0, but exact arithmetic on these
// f64 inputs gives κ_1 ≈ −1.5e-11 (AᵀM + MA is formed from entries ~2·10⁶ that cancel to
// ~3·10⁻¹¹). swc encloses AᵀM + MA to an ulp and proves κ_p > 0, so this is rejected.
system t
state x1, x2
mode 1 { A = [[61541.14732504293, 195463.7819965302], [-21809.498359372777, -61541.14732504295]]; b = [0.0, 0.0] }
lyapunov common quadratic { M = [[1.0, 2.8217589561657763], [2.8217589561657763, 8.962323606701773]] }
sampling 0.5
precision epsilon = 1
domain [-1e-09, 1e-09] x [-1e-09, 1e-09]
