// `epsilon auto` beside `epsilon = …`: ε given twice (issue 29, item 6).
system small
state x, y
mode 1 { A = [[-1, 0], [0, -2]]; b = [1, 0] }
lyapunov common quadratic { M = [[1, 0], [0, 1]] }
sampling 0.5
precision epsilon = 0.1, epsilon auto
domain [-2, 2] x [-2, 2]
