// Only η given, on a domain small against the flow error: R was first built for ε = 0, leaving
// the integrator's error no room (e ≤ ε + margin), and the mode was refused as unproven.
// The first guess is now ε = η (ε ≥ η always).
system nonlinear_eta_given_small_domain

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
precision eta = 0.002

domain [-0.02, 0.02] x [-0.05, 0.05]

