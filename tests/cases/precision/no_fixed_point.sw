// SCOTS's pendulum (specs/pendulum_scots.sw) at a sampling period of 0.46 with η given: each
// round of settling ε enlarges the tubes and R, which lowers κ, which raises ε, until the metric
// no longer contracts on R (issue 29, item 2: no fixed point, said with the numbers). At 0.45 it
// settles.
system no_fixed_point

const u = 0.4   // torque, rad/s²

state theta "angle θ [rad]", omega "angular velocity ω [rad/s]"

mode minus {
  der theta = omega
  der omega = -sin(theta) - omega - u
}
mode zero {
  der theta = omega
  der omega = -sin(theta) - omega
}
mode plus {
  der theta = omega
  der omega = -sin(theta) - omega + u
}

lyapunov common quadratic { M = [[0.6, 0.4], [0.4, 1]] }

sampling 0.46
// η = 0.002/√2: the spacing 2η/√n is 0.002.
precision eta = 0.00141421356237309505

domain [-1, 1] x [-1, 1]
