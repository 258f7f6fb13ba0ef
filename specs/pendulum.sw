// A damped pendulum driven by a motor with three torque settings, kept swinging: the
// pendulum equation m·l²·θ̈ = −m·g·l·sin θ − k·l²·θ̇ + τ of Khalil, *Nonlinear Systems*
// (3rd ed., Sec. 1.2.1), per unit m·l², with l = 1 m, damping k/m = 2 s⁻¹ and torque
// τ/(m·l²) ∈ {−2, 0, 2} rad/s². Every mode has a stable equilibrium (θ = 0 or sin θ = ±2/9.81),
// and each lies in the avoid box around the rest position: the controller has to pump energy
// so that the pendulum never settles, while |θ| ≤ 0.6 rad and |θ̇| ≤ 1.5 rad/s.
//
// The modes are nonlinear (sin θ). swc certifies them on the region R the plant can visit
// (the domain inflated by ε and by one sampling period of motion): the metric M contracts
// wherever cos θ ≥ 0.36 or so, i.e. for |θ| ≤ 1.2 (M from a grid search of the worst-case
// rate over that range), and the flows are Taylor series with a proven error bound
// (docs/theory.md, "Nonlinear modes").
system pendulum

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

domain [-0.6, 0.6] x [-1.5, 1.5]
avoid  [-0.25, 0.25] x [-0.6, 0.6]
