// The model stage's checks of disturbances and measurement errors: a box of the wrong size, an
// inverted interval, two disturbances in one mode, a negative measurement bound.
system bad_disturbances
state x1, x2
mode 1 { A = [[-1, 0], [0, -1]]; disturbance [0, 1]; disturbance [0, 0] x [0, 0] }
mode 2 { A = [[-1, 0], [0, -1]]; disturbance [1, 0] x [0, 0] }
lyapunov common quadratic { M = [[1, 0], [0, 1]] }
sampling 0.1
precision epsilon = 0.1
measurement error [0.01, -0.01]
domain [-1, 1] x [-1, 1]
