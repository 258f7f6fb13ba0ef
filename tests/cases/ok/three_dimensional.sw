// A three-dimensional, three-mode affine system with a common certificate (identity):
// every mode is -I plus a skew part, so AᵀM + MA = -2I and κ_p = 1 for all modes.
system rotors
state x, y, z
mode a { A = [[-1, 1, 0], [-1, -1, 0], [0, 0, -1]]; b = [1, 0, 0] }
mode b { A = [[-1, 0, 2], [0, -1, 0], [-2, 0, -1]]; b = [0, 1, 0] }
mode c { der x = -x; der y = -y + 0.5*z; der z = -0.5*y - z + 1 }
lyapunov common quadratic { M = [[1, 0, 0], [0, 1, 0], [0, 0, 1]] }
sampling 0.25
precision ε = 0.2
domain [-1, 1] × [-1, 1] × [0, 1]
