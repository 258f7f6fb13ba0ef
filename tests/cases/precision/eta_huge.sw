// η so large that ε = (η + e)/f overflows: refused, not "ε = ∞" (issue 14).
system t
state x, y
mode 1 { A = [[-1, 0], [0, -1]]; b = [0.5, 0] }
mode 2 { A = [[-1, 0], [0, -1]]; b = [-0.5, 0] }
lyapunov common quadratic { M = [[1, 0], [0, 1]] }
sampling 0.5
precision eta = 1e308
domain [-2, 2] x [-2, 2]
