// specs/pendulum_scots.sw with the certificate left to the compiler: `lyapunov … auto` with
// nonlinear modes searches M by semidefinite programming on the vertex matrices of the modes'
// interval Jacobians over the region R the reach tubes give (docs/theory.md, "Certificates for
// nonlinear modes"), then proves κ on R as for a given M. R depends on ε and ε on M, so the
// search and the check run in rounds, each on the R the previous one settled on. Needs the
// `sdp` feature; it finds a smaller ε for the same lattice than the hand M (ε/η 36.7 against
// 39.7).
system pendulum_scots_auto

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

lyapunov common quadratic auto

sampling 0.3
// η = 0.002/√2: the spacing 2η/√n is 0.002.
precision eta = 0.00141421356237309505

domain [-1, 1] x [-1, 1]
