// A `stay` target must lie inside the domain, as a `reach` one.
system t
state x, y
mode 1 { A = [[-1, 0], [0, -1]]; b = [0.5, 0] }
mode 2 { A = [[-1, 0], [0, -1]]; b = [-0.5, 0] }
lyapunov common quadratic { M = [[1, 0], [0, 1]] }
sampling 0.5
precision epsilon = 0.5
domain [-2, 2] x [-2, 2]
stay [1, 3] x [0, 1]
