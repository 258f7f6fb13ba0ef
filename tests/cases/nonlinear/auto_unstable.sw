// `auto` on the inverted pendulum around its upright position (θ'' = sin θ − θ'): the Jacobian
// at the origin has the eigenvalue (√5 − 1)/2 > 0, so no metric contracts there and no search
// can succeed; the refusal names the point and says to exclude it (issue 29, items 3 and 5).
system upright
state theta, omega
mode a { der theta = omega
  der omega = sin(theta) - omega }
lyapunov common quadratic auto
sampling 0.1
precision epsilon = 0.1
domain [-0.5, 0.5] x [-0.5, 0.5]
