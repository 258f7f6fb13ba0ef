// An M with condition 10¹⁶ (A = −I, so κ = 1 for any M): certified, with proven (outward)
// eigenvalue bounds rather than a false "does not decrease" (issue 14, 4th section).
system t
state x, y
mode 1 { A = [[-1, 0], [0, -1]]; b = [0.5, 0] }
mode 2 { A = [[-1, 0], [0, -1]]; b = [-0.5, 0] }
sampling 0.5
precision eta = 0.5
domain [-2, 2] x [-2, 2]
lyapunov common quadratic { M = [[1e16, 0], [0, 1]] }
