// The vehicle maze of SCOTS v0.2 (`examples/vehicle`): a kinematic car that must reach a parking
// box through a maze of 15 walls. No stability certificate exists (the car has no equilibrium it
// is drawn to), so swc builds the over-approximating abstraction on cells (docs/theory.md, "The
// abstraction on cells") with every transition proven.
//
// The state is the position (x, y) and the heading θ; the inputs are the speed v and the
// steering angle ω, each on SCOTS's input grid (the multiples of 0.3 in [−1, 1]: −0.9, …, 0.9,
// 7 × 7 = 49 modes, `u[v=…,w=…]`), sampled every 0.3 s. SCOTS's state grid has its points at
// the multiples of 0.2 in [0, 10]² × [−3.5, 3.5] with a cell of width 0.2 around each; the same
// cells here cover [−0.1, 10.1]² × [−3.5, 3.5]: 51 × 51 × 35 = 91 035.
system vehicle

state x "x [m]", y "y [m]", theta "heading θ [rad]"

input v in [-0.9, 0.9] step 0.3
input w in [-0.9, 0.9] step 0.3

// ẋ = v cos(α + θ)/cos α, ẏ = v sin(α + θ)/cos α, θ' = v tan ω, α = atan(tan ω / 2).
mode u(v, w) {
  der x = v * cos(atan(tan(w) / 2) + theta) / cos(atan(tan(w) / 2))
  der y = v * sin(atan(tan(w) / 2) + theta) / cos(atan(tan(w) / 2))
  der theta = v * tan(w)
}

lyapunov none
sampling 0.3
precision cells = [0.2, 0.2, 0.2]

domain [-0.1, 10.1] x [-0.1, 10.1] x [-3.5, 3.5]

avoid [1, 1.2] x [0, 9] x [-3.5, 3.5]
    | [2.2, 2.4] x [0, 5] x [-3.5, 3.5]
    | [2.2, 2.4] x [6, 10] x [-3.5, 3.5]
    | [3.4, 3.6] x [0, 9] x [-3.5, 3.5]
    | [4.6, 4.8] x [1, 10] x [-3.5, 3.5]
    | [5.8, 6] x [0, 6] x [-3.5, 3.5]
    | [5.8, 6] x [7, 10] x [-3.5, 3.5]
    | [7, 7.2] x [1, 10] x [-3.5, 3.5]
    | [8.2, 8.4] x [0, 8.5] x [-3.5, 3.5]
    | [8.4, 9.3] x [8.3, 8.5] x [-3.5, 3.5]
    | [9.3, 10] x [7.1, 7.3] x [-3.5, 3.5]
    | [8.4, 9.3] x [5.9, 6.1] x [-3.5, 3.5]
    | [9.3, 10] x [4.7, 4.9] x [-3.5, 3.5]
    | [8.4, 9.3] x [3.5, 3.7] x [-3.5, 3.5]
    | [9.3, 10] x [2.3, 2.5] x [-3.5, 3.5]

reach [9, 9.5] x [0, 0.5] x [-3.5, 3.5]
