// A nonlinear mode whose nonlinearity is inactive on the region the plant can visit:
// max(x, −100) = x above −100. It is certified as nonlinear (Taylor posts with a proven e), and
// its successor sets equal those of the affine form (tests/nonlinear.rs).
system inactive
state x, y
mode 1 { der x = -max(x, -100) + 0.5; der y = -y }
mode 2 { der x = -x - 0.5; der y = -y + 0.25 }
lyapunov common quadratic { M = [[1, 0], [0, 1]] }
sampling 0.5
precision eta = 0.1
domain [-2, 2] x [-2, 2]
