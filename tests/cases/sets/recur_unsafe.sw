// A `recur` target inside an avoid box can never be visited: refused by check.
system t
state x, y
mode 1 { A = [[-1, 0], [0, -1]]; b = [0.5, 0] }
mode 2 { A = [[-1, 0], [0, -1]]; b = [-0.5, 0] }
lyapunov common quadratic { M = [[1, 0], [0, 1]] }
sampling 0.5
precision epsilon = 0.5
domain [-2, 2] x [-2, 2]
avoid [-1, 1] x [-1, 1]
recur [-0.5, 0.5] x [-0.5, 0.5]
