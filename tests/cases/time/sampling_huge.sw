// Issue 14: a sampling period so long that the matrix exponential did not return (it hung);
// refused before any flow is computed.
system t
state x, y
mode 1 { A = [[-1, 0], [0, -1]]; b = [0.5, 0] }
mode 2 { A = [[-1, 0], [0, -1]]; b = [-0.5, 0] }
lyapunov common quadratic { M = [[1, 0], [0, 1]] }
sampling 1e40
precision epsilon = 0.5
domain [-2, 2] x [-2, 2]
