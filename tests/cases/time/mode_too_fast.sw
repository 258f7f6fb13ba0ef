// Issue 14: modes so fast that the flow over one period is meaningless in floating point (it
// wrote NAN into ctrl.c); refused before any flow is computed.
system t
state x, y
mode 1 { A = [[-1e80, 0], [0, -1e80]]; b = [0.5, 0] }
mode 2 { A = [[-1e80, 0], [0, -1e80]]; b = [-0.5, 0] }
lyapunov common quadratic { M = [[1, 0], [0, 1]] }
sampling 0.5
precision epsilon = 0.5
domain [-2, 2] x [-2, 2]
