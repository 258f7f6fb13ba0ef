// A dwell time of 5·10⁸ periods: lattice points × modes × N exceeds what swc can index; `check` says so (it used to accept it and `synth` then blamed the precision), naming the dwell (issue 14).
system t
state x, y
mode 1 { A = [[-1, 0], [0, -1]]; b = [0.5, 0] }
mode 2 { A = [[-1, 0], [0, -1]]; b = [-0.5, 0] }
lyapunov common quadratic { M = [[1, 0], [0, 1]] }
sampling 0.5
precision epsilon = 0.5
dwell 5e8
domain [-2, 2] x [-2, 2]
