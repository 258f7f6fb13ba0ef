// A spec states one objective: `stay` after `reach` is refused, pointing at both (issue 12).
system t
state x, y
mode 1 { A = [[-1, 0], [0, -1]]; b = [0.5, 0] }
mode 2 { A = [[-1, 0], [0, -1]]; b = [-0.5, 0] }
lyapunov common quadratic { M = [[1, 0], [0, 1]] }
sampling 0.5
precision epsilon = 0.5
domain [-2, 2] x [-2, 2]
reach [0, 1] x [0, 1]
stay [0, 1] x [0, 1]
