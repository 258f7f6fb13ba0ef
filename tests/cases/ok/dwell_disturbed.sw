// The paper's second example (specs/dwell.sw, Thm 4.2 with dwell 2) on a coarser lattice, with
// a disturbance on both modes (mode 2's its own) and a measurement error: ε is derived from η
// and grows to pay for them (issue 30).
system two_modes

state x1, x2

mode 1 {
  A = [[-0.25, 1], [-2, -0.25]]
  b = [-0.25, -2]
}
mode 2 {
  A = [[-0.25, 2], [-1, -0.25]]
  b = [0.25, 1]
  disturbance [-0.02, 0.02] x [-0.01, 0.01]
}

lyapunov multiple quadratic {
  M[1] = [[2, 0], [0, 1]]
  M[2] = [[1, 0], [0, 2]]
}

sampling 0.5
dwell 2
precision eta = 1/(10*sqrt(2))

// Both modes pushed by up to 0.01 on each axis; mode 2 by more on x1.
disturbance [-0.01, 0.01] x [-0.01, 0.01]
measurement error [0.01, 0.01]

domain [-6, 6] x [-4, 4]
avoid  [-1.5, 1.5] x [-1, 1]
