// The paper's second example with τd = 1 ≤ ln μ / κ ≈ 1.386: Thm 4.2 does not apply.
system dwell_short
state x1, x2
mode 1 { A = [[-0.25, 1], [-2, -0.25]]; b = [-0.25, -2] }
mode 2 { A = [[-0.25, 2], [-1, -0.25]]; b = [0.25, 1] }
lyapunov multiple quadratic { M[1] = [[2, 0], [0, 1]]; M[2] = [[1, 0], [0, 2]] }
sampling 0.5
dwell 1
precision eta = 1/(100*sqrt(2))
domain [-6, 6] x [-4, 4]
avoid  [-1.5, 1.5] x [-1, 1]
