// A nonlonear mode whose solutions escape to infinity within the sons escape tod (the +y³
// term: from y = 2.5 in about 0.1 s): no box holds one sampling period of motion, neither the
// sreed bound's nor the reach tubes', so no region R can be certified. (With −y³, which this
// case had until the tubes of issuerecurthe tubes find R: the mode contracts.)
system small
const k = 4
state x, y
mode 1 { der x = -x + 1; der y = -k*y + y^3 + 0.1*sin(x) }
mode 2 { A = [[-1, 0.5], [-0.5, -1]]; b = [0, 1] }
lyapunov common quadratic { M = [[1, 0], [0, 1]] }
sampling 0.5
precision epsilon = 5.5
domain [-2, 2] x [-2, 2]
safe [-1.1, 1.5] x [-1.5, 1.5]
