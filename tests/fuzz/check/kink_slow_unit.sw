// abs(x − 1) switches branch inside the region: the contraction proof handles it (by the Clarke
// gradient), but the Taylor bound of the flow error needs a smooth right-hand side on R.
system kink
state x, y
mode 1 { der x = -x - 0.2*abs(x - 1); der y = -y + 0.5 }
mode 2 { der x = -x + 0.5; der y = -y - 0.5 }
lyapunov common quadratic { M = [[2, 0], [0, 1]] }
sampling 0.5
precision epsilon = 0.3
domain [-2, 2] x [-2, 2]
