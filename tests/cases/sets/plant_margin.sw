// `guarantee plant` with a safe box narrower than twice ε + δ: the plant cannot be kept in it
// at every time by this abstraction; refused at the box.
system narrow
state x, y
mode 1 { A = [[-1, 0], [0, -1]]; b = [1, 0] }
mode 2 { A = [[-1, 0], [0, -1]]; b = [-1, 0] }
lyapunov common quadratic { M = [[1, 0], [0, 1]] }
sampling 0.2
precision eta = 0.01
domain [-2, 2] x [-2, 2]
safe   [-1, 1] x [-0.1, 0.1]
guarantee plant
