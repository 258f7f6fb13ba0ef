// Issue 9, item 4: a mode turning half a circle per period. At the sampling instants the plant
// avoids the deflated avoid box, but at t = 0.5 it is inside it: the guarantee is one of
// sampling instants, and the excursion bound δ says what holds between them.
system spin
state x, y
mode 1 { A = [[-0.2, pi], [-pi, -0.2]]; b = [0, 0] }
mode 2 { A = [[-0.2, pi], [-pi, -0.2]]; b = [0.1, 0] }
lyapunov common quadratic { M = [[1, 0], [0, 1]] }
sampling 1
precision epsilon = 0.3
domain [-2, 2] x [-2, 2]
avoid [-0.5, 0.5] x [-1.4, -0.4]
