// The inverted pendulum around its upright position (θ'' = sin θ − θ'): the Jacobian at the
// origin has the eigenvalue (√5 − 1)/2 > 0, so no metric contracts there and the help says so
// instead of "choose another M" (issue 29, item 5).
system upright
state theta, omega
mode a { der theta = omega
  der omega = sin(theta) - omega }
lyapunov common quadratic { M = [[1, 0.2], [0.2, 1]] }
sampling 0.1
precision epsilon = 0.1
domain [-0.5, 0.5] x [-0.5, 0.5]
