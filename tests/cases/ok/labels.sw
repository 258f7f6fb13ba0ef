system s
state x "position [m]", y "velocity [m/s]"
mode 1 { der x = -x; der y = -y }
lyapunov common quadratic { M = [[1, 0], [0, 1]] }
sampling 0.5
precision eta = 0.1
domain [-1, 1] x [-1, 1]
