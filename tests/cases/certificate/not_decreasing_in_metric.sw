// Mode 2 is stable but not contracting in the metric M = diag(1, 25).
system small
const k = 2
state x, y
mode 1 { der x = -x + 1; der y = -k*y }
mode 2 { A = [[-0.1, 5], [-5, -0.1]]; b = [0, 1] }
lyapunov common quadratic { M = [[1, 0], [0, 25]] }
sampling 0.5
precision epsilon = 0.5
domain [-2, 2] x [-2, 2]
safe [-1.5, 1.5] x [-1.5, 1.5]
