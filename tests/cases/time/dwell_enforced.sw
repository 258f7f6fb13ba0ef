// The written dwell 2.0000000018 is accepted as N = 4 periods of τs = 0.5 (τd/τs is within
// 10⁻⁹ of 4), so the abstraction enforces N·τs = 2, which is *below* ln μ / κ = 2.000000001
// (κ = 0.17328679505034002 with M₁ = diag(2, 1), M₂ = diag(1, 2), μ = √2). Thm 4.2's
// conditions are checked with N·τs, not with the written τd: rejected.
system two_modes
state x1, x2
mode 1 {
  A = [[-0.17328679505034002, 1], [-2, -0.17328679505034002]]
  b = [-0.25, -2]
}
mode 2 {
  A = [[-0.17328679505034002, 2], [-1, -0.17328679505034002]]
  b = [0.25, 1]
}
lyapunov multiple quadratic {
  M[1] = [[2, 0], [0, 1]]
  M[2] = [[1, 0], [0, 2]]
}
sampling 0.5
dwell 2.0000000018
precision eta = 1/(100*sqrt(2))
domain [-6, 6] x [-4, 4]
avoid  [-1.5, 1.5] x [-1, 1]
