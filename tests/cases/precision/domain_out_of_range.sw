// A domain of ±1e300: the flow error bound overflows; said so, with the scale as the cause.
system domain_out_of_range
state x
mode 1 { A = [[-1]] }
lyapunov common quadratic { M = [[1]] }
sampling 0.1
precision epsilon = 0.1
domain [-1e300, 1e300]
