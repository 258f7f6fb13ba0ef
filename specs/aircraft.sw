// The DC-9 landing of SCOTS v0.2 (`examples/aircraft`): the velocity V, the flight path angle γ
// and the altitude h of an aircraft on its final approach, with the thrust T and the angle of
// attack α as inputs, and a disturbance on the velocity and the angle (wind, w = (0.108, 0.002,
// 0) as SCOTS has it). No certificate exists (the plant is not incrementally stable in h), so
// swc builds the over-approximating abstraction on cells with the disturbance in every
// enclosure (docs/theory.md, "The abstraction on cells"): 362 × 66 × 334 = 7 979 928 cells of
// SCOTS's widths, 2 × 8 inputs (T ∈ {0, 32000} N, α ∈ {0, 1.125°, …, 7.875°}), τs = 0.25 s.
//
// The target is SCOTS's touchdown box 63 ≤ V ≤ 75, −3° ≤ γ ≤ 0, 0 ≤ h ≤ 2.5 without SCOTS's
// extra bound on the vertical speed (−0.91 ≤ V·sin γ: swc's targets are boxes). The cells cover
// [58, 83] × [−3°, 0] × [0, 56] (SCOTS's grid points are the multiples of the widths inside it,
// a half cell away: the same number of cells). `swc synth` takes about 75 s and 4.8 GiB on a
// 2-core machine; `swc check` estimates 12.4 GiB (every row at its largest), so give
// `--max-memory 16G` where the default budget (half the RAM) is below that (bench/cells.md).
system aircraft

const m = 60000    // mass [kg]
const g = 9.81

state v "velocity V [m/s]", gamma "flight path angle γ [rad]", h "altitude h [m]"

input thrust in [0, 32000] step 32000
input alpha in [0, 7.875*pi/180] step 9/8*pi/180

mode u(thrust, alpha) {
  der v = (thrust*cos(alpha) - (2.7 + 3.08*(1.25 + 4.2*alpha)^2)*v^2 - m*g*sin(gamma))/m
  der gamma = (thrust*sin(alpha) + 68.6*(1.25 + 4.2*alpha)*v^2 - m*g*cos(gamma))/(m*v)
  der h = v*sin(gamma)
}

disturbance [-0.108, 0.108] x [-0.002, 0.002] x [0, 0]

sampling 0.25
precision cells = [25/362, 3*pi/180/66, 56/334]

domain [58, 83] x [-3*pi/180, 0] x [0, 56]
reach [63, 75] x [-3*pi/180, 0] x [0, 2.5]
