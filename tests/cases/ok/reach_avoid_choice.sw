// Issue 9 reproducer: under `choice` the nearest winning successor can stall; the closed loop
// must move to successors with fewer steps and reach the target from (-0.32, 0.74) in 2 periods.
system ra_choice
state x1, x2
mode 1 { A = [[-1.04, -1.81], [1.81, -1.04]]; b = [-1.29, 0.035] }
mode 2 { A = [[-1.34, -1.36], [1.36, -1.34]]; b = [0.8, 1.15] }
lyapunov common quadratic { M = [[1, 0], [0, 1]] }
sampling 0.5
precision epsilon = 0.38
domain [-2, 2] x [-2, 2]
safe [-1.8, 1.8] x [-1.8, 1.8]
avoid [-1.29, -0.64] x [-1.19, -0.63]
reach [-0.75, -0.63] x [-0.12, 0.25]
semantics choice
