// Three modes with a dwell time and certificates found by the compiler (issue 15; build with
// `--features sdp`). Mode 3 is not contracting in the identity metric, and no quadratic
// certificate is far better than another for the dwell bound ln μ/κ: what matters with a dwell
// given is the lattice, ε/η. The search maximises the factor of Thm 4.2's eq. (4.3) over κ, μ
// and the matrices: ε/η ≈ 15.8 (29 651 points), against 27.14 (86 955) for the hand-written
// M₁ = [[1.5, 0], [0, 1]], M₂ = [[1, 0], [0, 1.5]], M₃ = [[1.125, 0.375], [0.375, 1.125]] and
// 88.7 (933 255) for the one the previous search returned by minimising ln μ/κ (issue 15).
system three_dwell
state x1, x2
mode 1 { A = [[-0.3125, 1.0], [-1.5, -0.3125]]; b = [-0.5, -1] }
mode 2 { A = [[-0.375, 1.5], [-1.0, -0.375]]; b = [0.5, 0.75] }
mode 3 { A = [[0.0625, 1.5], [-1.5, -0.9375]]; b = [-0.5, 0.25] }
lyapunov multiple quadratic auto
sampling 0.5
dwell 1.5
precision epsilon = 0.45
domain [-4, 4] x [-3, 3]
avoid [-1, 1] x [-0.5, 0.5]
