// A nonlinear mode whose solutions escape to infinity within the sampling period (the +y³
// term: from y = 2.5 in about 0.1 s): no box holds one sampling period of motion, neither the
// speed bound's nor the reach tubes', so no region R can be certified. (With −y³, which this
// case had until the tubes of issue 29, the tubes find R: the mode contracts.)
system small
const k = 2
state x, y
mode 1 { der x = -x + 1; der y = -k*y + y^3 + 0.1*sin(x) }
mode 2 { A = [[-1, 0.5], [-0.5, -1]]; b = [0, 1] }
lyapunov common quadratic { M = [[1, 0], [0, 1]] }
sampling 0.5
precision epsilon = 0.5
domain [-2, 2] x [-2, 2]
safe [-1.5, 1.5] x [-1.5, 1.5]
