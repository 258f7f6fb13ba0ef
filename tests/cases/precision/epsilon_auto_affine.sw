// `precision epsilon auto` with affine modes only: η = f·ε − e grows with ε, so the lattice only
// shrinks as ε grows and there is nothing to search (issue 29, item 6).
system small
state x, y
mode 1 { A = [[-1, 0], [0, -2]]; b = [1, 0] }
mode 2 { A = [[-1, 0.5], [-0.5, -1]]; b = [0, 1] }
lyapunov common quadratic { M = [[1, 0], [0, 1]] }
sampling 0.5
precision epsilon auto
domain [-2, 2] x [-2, 2]
