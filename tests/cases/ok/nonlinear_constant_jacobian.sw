// `der` equations that look nonlinear but whose Jacobian is constant (0·sin y, (2x)/2, a square
// that cancels): the mode is affine, lowered to A x + b exactly, and certified as one
// (tests/nonlinear.rs: the same controller as the matrix form, byte for byte).
system looks_nonlinear
state x, y
mode 1 {
  der x = -(2*x)/2 + 0.5 + 0*sin(y)
  der y = -y + 0*exp(x)
}
mode 2 {
  der x = -x - 0.5
  der y = -y*1 + 0*cos(x)
}
lyapunov common quadratic { M = [[1, 0], [0, 1]] }
sampling 0.5
precision epsilon = 0.5
domain [-2, 2] x [-2, 2]
