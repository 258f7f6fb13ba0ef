// A = −1e308·I with τs = 1e-300: ‖A‖τs is moderate, but AᵀM + MA overflows (κ was NaN).
system mode_out_of_range
state x, y
mode 1 { A = [[-1e308, 0], [0, -1e308]] }
lyapunov common quadratic { M = [[1, 0], [0, 1]] }
sampling 1e-300
precision epsilon = 0.1
domain [-1, 1] x [-1, 1]
