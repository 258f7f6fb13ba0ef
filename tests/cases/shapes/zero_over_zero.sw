// 0/0 is reported as NaN, not as ∞ (issue 14, 4th section).
system t
state x, y
const c = 0/0
mode 1 { A = [[-1, 0], [0, -1]]; b = [c, 0] }
mode 2 { A = [[-1, 0], [0, -1]]; b = [-0.5, 0] }
lyapunov common quadratic { M = [[1, 0], [0, 1]] }
sampling 0.5
precision epsilon = 0.5
domain [-2, 2] x [-2, 2]
