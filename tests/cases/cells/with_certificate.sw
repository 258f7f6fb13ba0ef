// Cells beside a certificate.
state x
mode down { der x = -x }
lyapunov common quadratic { M = [[1]] }
sampling 0.1
precision cells = [0.1]
domain [0, 1]
