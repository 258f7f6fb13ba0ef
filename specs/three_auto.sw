// A three-mode, three-dimensional system of our own whose common certificate is found by the
// compiler (`auto`; build with `--features sdp`). It was built as A_p = D⁻¹(−I + K_p) with
// D = diag(1, 4, 0.25) and K_p skew-symmetric, so M = D is one common certificate; M = I is not
// (mode b is not contracting in the Euclidean norm), so the search has real work to do.
system three_auto
state x, y, z
mode a { A = [[-1, 1, 0], [-0.25, -0.25, 0], [0, 0, -4]]; b = [1, 0, 0] }
mode b { A = [[-1, 0, 2], [0, -0.25, 0], [-8, 0, -4]]; b = [0, 1, 0] }
mode c { A = [[-1, 0, 0], [0, -0.25, 0.25], [0, -4, -4]]; b = [0, 0, 1] }
lyapunov common quadratic auto
sampling 0.5
precision epsilon = 0.5
domain [-1, 1] x [-1, 1] x [0, 1]
