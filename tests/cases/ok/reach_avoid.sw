// A reach-avoid problem with a union of avoid boxes and the `choice` semantics.
system small
const k = 2
state x, y
mode 1 { der x = -x + 1; der y = -k*y }
mode 2 { A = [[-1, 0.5], [-0.5, -1]]; b = [0, 1] }
lyapunov common quadratic { M = [[1, 0], [0, 1]] }
sampling 0.5
precision epsilon = 0.5
domain [-2, 2] x [-2, 2]
safe [-1.5, 1.5] x [-1.5, 1.5]
avoid [-0.5, 0] x [-0.5, 0] | [0.5, 1] x [0.5, 1]
reach [0.75, 1.25] x [-0.3, 0.3]
semantics choice
