// A singular M with large entries: its smallest eigenvalue is 0, which double precision cannot
// tell from a small positive or negative one; reported as not provable, with the accuracy, not as
// a false eigenvalue (issue 14, 4th section).
system t
state x, y
mode 1 { A = [[-1, 0], [0, -1]]; b = [0.5, 0] }
mode 2 { A = [[-1, 0], [0, -1]]; b = [-0.5, 0] }
sampling 0.5
precision eta = 0.5
domain [-2, 2] x [-2, 2]
lyapunov common quadratic { M = [[1e12, 1e6], [1e6, 1]] }
