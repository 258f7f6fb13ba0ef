// M = 1e308·I: its eigenvalues overflow; refused as a scale, not as "λmin = NaN".
system out_of_range
state x1, x2
mode 1 { A = [[-1, 0], [0, -1]]; b = [0, 0] }
lyapunov common quadratic { M = [[1e308, 0], [0, 1e308]] }
sampling 0.1
precision epsilon = 0.1
domain [-1, 1] x [-1, 1]
