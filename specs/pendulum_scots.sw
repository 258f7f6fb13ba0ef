// The damped pendulum that SCOTS, Dionysos and CoSyMA users start from, on SCOTS's grid:
// θ' = ω, ω' = −sin θ − ω + u with the torque u ∈ {−0.4, 0, 0.4}, the domain [−1, 1]² and a
// lattice spacing of 0.002 (1 002 001 points), sampled every 0.3 s. Kept in the domain (safety).
//
// The modes are nonlinear (sin θ) and certified on the region R that the validated reach tubes
// of one period enclose (docs/theory.md, "The reach tube"): |θ| stays below about 1.34 over a
// period from the domain inflated by ε, where the metric M below contracts (it does for
// |θ| ≲ 1.5, cos θ bounded away from 0). With the crude speed bound that R replaced, every
// sampling period from 0.1 to 0.5 was refused (issue 29).
system pendulum_scots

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

sampling 0.3
// η = 0.002/√2: the spacing 2η/√n is 0.002.
precision eta = 0.00141421356237309505

domain [-1, 1] x [-1, 1]
