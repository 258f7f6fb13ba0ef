// The certificate search works on affine modes' matrices; a nonlinear mode needs a given M.
system pendulum
state theta, omega
mode push { der theta = omega; der omega = -9.81*sin(theta) - 2*omega + 2 }
mode free { A = [[0, 1], [-9.81, -2]]; b = [0, 0] }
lyapunov common quadratic auto
sampling 0.1
precision epsilon = 0.1
domain [-0.5, 0.5] x [-1, 1]
