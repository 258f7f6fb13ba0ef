// N = τd/τs = 10¹² periods: more than swc counts; said so, not "not an integer multiple" (issue 14).
system t
state x, y
mode 1 { A = [[-1, 0], [0, -1]]; b = [0.5, 0] }
mode 2 { A = [[-1, 0], [0, -1]]; b = [-0.5, 0] }
lyapunov common quadratic { M = [[1, 0], [0, 1]] }
sampling 0.5
precision epsilon = 0.5
dwell 5e11
domain [-2, 2] x [-2, 2]
