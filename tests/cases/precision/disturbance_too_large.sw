// ε given and a disturbance whose effect over one period alone exceeds what the theorem leaves
// for the lattice: refused at the box, with the largest multiple of it that would do.
system too_much
state x1, x2
mode 1 { A = [[-1, 0], [0, -1]]; b = [0.5, 0] }
mode 2 { A = [[-1, 0], [0, -1]]; b = [-0.5, 0] }
lyapunov common quadratic { M = [[1, 0], [0, 1]] }
sampling 0.1
precision epsilon = 0.1
disturbance [-1, 1] x [-1, 1]
domain [-1, 1] x [-1, 1]
