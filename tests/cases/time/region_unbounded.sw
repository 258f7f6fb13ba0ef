// A nonlinear mode whose speed grows faster than the box around the domain (the y³ term): no
// box holds one sampling period of motion, so no region R can be certified.
system small
const k = 2
state x, y
mode 1 { der x = -x + 1; der y = -k*y - y^3 + 0.1*sin(x) }
mode 2 { A = [[-1, 0.5], [-0.5, -1]]; b = [0, 1] }
lyapunov common quadratic { M = [[1, 0], [0, 1]] }
sampling 0.5
precision epsilon = 0.5
domain [-2, 2] x [-2, 2]
safe [-1.5, 1.5] x [-1.5, 1.5]
