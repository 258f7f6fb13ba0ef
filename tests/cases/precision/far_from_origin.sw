// A domain near 1e14 but 2 wide: e is rounding at that magnitude; the help says to shift.
system far_from_origin
state x1, x2
mode 1 { A = [[-1, 0], [0, -1]]; b = [0, 0] }
lyapunov common quadratic { M = [[1, 0], [0, 1]] }
sampling 0.1
precision epsilon = 0.01
domain [1e14, 1e14+1] x [-1, 1]
