// Recurrence on the two-mode system of Girard, Pola, Tabuada, Sec. 5.2 (specs/dwell.sw: same
// dynamics, certificates, dwell time and precision, so ε ≈ 0.333 and 7 696 008 symbolic states).
// Goal: patrol around the obstacle [-1.5, 1.5] × [-1, 1] — visit the region above it,
// [-1, 1] × [2, 4], again and again, never entering the obstacle or leaving [-6, 6] × [-4, 4].
// `swc synth` reports the longest time between two visits its controller allows.
system patrol

state x1, x2

mode 1 {
  A = [[-0.25, 1], [-2, -0.25]]
  b = [-0.25, -2]
}
mode 2 {
  A = [[-0.25, 2], [-1, -0.25]]
  b = [0.25, 1]
}

lyapunov multiple quadratic {
  M[1] = [[2, 0], [0, 1]]
  M[2] = [[1, 0], [0, 2]]
}

sampling 0.5
dwell 2
precision eta = 1/(100*sqrt(2))

domain [-6, 6] x [-4, 4]
avoid  [-1.5, 1.5] x [-1, 1]
recur  [-1, 1] x [2, 4]
