// The damped pendulum of SCOTS v0.2's growth-bound example without a certificate: at a sampling
// period of 0.5 s no quadratic certificate exists on this domain (specs/pendulum_scots.sw, the
// certified one, needs 0.3 s), so swc builds the over-approximating abstraction on cells
// (docs/theory.md, "The abstraction on cells"). θ' = ω, ω' = −sin θ − ω + u with the torque u on
// SCOTS's input grid {−0.4, 0, 0.4}; SCOTS's state grid has its points at the multiples of 0.002
// in [−1, 1]² with a cell of width 0.002 around each: the same 1 001 × 1 001 cells here. Kept in
// the domain (safety).
system pendulum_cells

state theta "angle θ [rad]", omega "angular velocity ω [rad/s]"

input u in [-0.4, 0.4] step 0.4

mode torque(u) {
  der theta = omega
  der omega = -sin(theta) - omega + u
}

sampling 0.5
precision cells = [0.002, 0.002]

domain [-1.001, 1.001] x [-1.001, 1.001]
