// specs/pendulum.sw with a torque disturbance and a sensor error (issue 30, item 3): the region
// R is built from reach tubes that take w as an interval input, κ is proven on it, and each
// mode's effect is the δ-GAS bound (1 − e^{−κτs})/κ·sup‖w‖_M; η shrinks to pay for it.
system pendulum_torque

const g = 9.81   // gravity over length, s⁻²
const c = 2      // damping, s⁻¹
const u = 2      // torque, rad/s²

state theta "angle θ [rad]", omega "angular velocity ω [rad/s]"

mode minus {
  der theta = omega
  der omega = -g*sin(theta) - c*omega - u
}
mode zero {
  der theta = omega
  der omega = -g*sin(theta) - c*omega
}
mode plus {
  der theta = omega
  der omega = -g*sin(theta) - c*omega + u
}

lyapunov common quadratic { M = [[7, 1], [1, 1]] }

sampling 0.1
precision epsilon = 0.15

// A torque disturbance of up to 0.02 rad/s² (1 % of u) on every mode.
disturbance [0, 0] x [-0.02, 0.02]
measurement error [0.002, 0.01]

domain [-0.6, 0.6] x [-1.5, 1.5]
avoid  [-0.25, 0.25] x [-0.6, 0.6]
