// The pendulum over a domain that reaches past θ = π/2, where cos θ < 0: no metric contracts
// there. The diagnostic names the mode, the box and a point with the measured rate.
system pendulum
state theta, omega
mode push { der theta = omega; der omega = -9.81*sin(theta) - 2*omega + 2 }
mode free { der theta = omega; der omega = -9.81*sin(theta) - 2*omega }
lyapunov common quadratic { M = [[7, 1], [1, 1]] }
sampling 0.1
precision epsilon = 0.1
domain [-0.5, 2] x [-1, 1]
