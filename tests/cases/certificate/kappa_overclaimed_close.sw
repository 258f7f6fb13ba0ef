// A claimed κ = 1 where the proven rate is 1 − 7·10⁻¹⁶: both printed with the digits that differ (issue 14).
system t
state x, y
mode 1 { A = [[-1, 0], [0, -1]]; b = [0.5, 0] }
mode 2 { A = [[-1, 0], [0, -1]]; b = [-0.5, 0] }
lyapunov common quadratic { M = [[1, 0], [0, 1]]; kappa = 1 }
sampling 0.5
precision epsilon = 0.5
domain [-2, 2] x [-2, 2]
