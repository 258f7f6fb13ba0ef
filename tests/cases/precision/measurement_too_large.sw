// A measurement error larger than (α/ᾱ)·ε: no initial symbolic state is related to the plant
// for sure, whatever the lattice.
system blurred
state x1, x2
mode 1 { A = [[-1, 0], [0, -1]]; b = [0.5, 0] }
mode 2 { A = [[-1, 0], [0, -1]]; b = [-0.5, 0] }
lyapunov common quadratic { M = [[1, 0], [0, 1]] }
sampling 0.1
precision epsilon = 0.1
measurement error [0.08, 0.08]
domain [-1, 1] x [-1, 1]
