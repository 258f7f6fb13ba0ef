// `x**3`: the power operator of other languages; the help says it is `^` (issue 35, item 4).
system s
state x
mode a { der x = -x**3 }
lyapunov common quadratic { M = [[1]] }
sampling 0.1
precision epsilon = 0.1
domain [-1, 1]
