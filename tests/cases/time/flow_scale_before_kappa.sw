// ‖A‖·τs = 1e100: the flow-scale check comes before κ (whose LMI would be meaningless).
system flow_scale_before_kappa
state x1, x2
mode 1 { A = [[-1e100, 0], [0, -1]]; b = [0, 0] }
lyapunov common quadratic { M = [[1, 0], [0, 1]] }
sampling 1
precision eta = 0.05
domain [-1, 1] x [-1, 1]
