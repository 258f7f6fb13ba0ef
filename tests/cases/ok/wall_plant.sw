// Issue 30, item 6: a 0.5-wide wall between the start and the target, and modes fast enough
// (up to 1.2 a period) to jump it between two samples. With the paper's meaning nothing of the
// wall is guaranteed avoided at every time; with `guarantee plant` the synthesis keeps every
// symbolic state ε + δ away from it (and ε + δ inside the domain), so the plant is never inside
// the wall as written and never leaves the domain, at any time.
system wall
state x, y
// Each mode drives the plant towards a corner.
mode nw { A = [[-1, 0], [0, -1]]; b = [-4, 4] }
mode ne { A = [[-1, 0], [0, -1]]; b = [4, 4] }
mode sw { A = [[-1, 0], [0, -1]]; b = [-4, -4] }
mode se { A = [[-1, 0], [0, -1]]; b = [4, -4] }
lyapunov common quadratic { M = [[1, 0], [0, 1]] }
sampling 0.1
precision eta = 0.02
domain [-5, 5] x [-5, 5]
avoid  [-1, -0.5] x [-5, 0]
reach  [-4, -2] x [-4, -2]
guarantee plant
