// `epsilon auto` with η given: the lattice is fixed by η and ε is the smallest the theorem
// allows, as without `auto` (issue 29, item 6); accepted also with affine modes only.
system small
state x, y
mode 1 { A = [[-1, 0], [0, -2]]; b = [1, 0] }
mode 2 { A = [[-1, 0.5], [-0.5, -1]]; b = [0, 1] }
lyapunov common quadratic { M = [[1, 0], [0, 1]] }
sampling 0.5
precision epsilon auto, eta = 0.05
domain [-2, 2] x [-2, 2]
