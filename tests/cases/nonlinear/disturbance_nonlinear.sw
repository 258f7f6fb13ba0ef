// A disturbance on a nonlinear mode: the reach tube does not take one yet, so it is refused
// (issue 30); the affine mode's disturbance alone would be accepted.
system disturbed_pendulum
state x, y
mode 1 { der x = y; der y = -sin(x) - y; disturbance [0, 0] x [-0.01, 0.01] }
mode 2 { der x = -x; der y = -y }
lyapunov common quadratic { M = [[1, 0], [0, 1]] }
sampling 0.1
precision eta = 0.05
domain [-0.5, 0.5] x [-0.5, 0.5]
disturbance [-0.01, 0.01] x [-0.01, 0.01]
