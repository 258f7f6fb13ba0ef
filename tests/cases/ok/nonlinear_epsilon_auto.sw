// `precision epsilon auto` (issue 29, item 6): specs/pendulum.sw sampled every 0.05 s with ε left
// to the search. A larger ε lets η grow, until the region R reaches angles where the metric no
// longer contracts and κ falls: the lattice is fewest near ε ≈ 0.42, and ε ≥ 0.75 is refused.
// `check` lists every ε tried.
system pendulum
const g = 9.81
const c = 2
const u = 2
state theta, omega
mode minus { der theta = omega; der omega = -g*sin(theta) - c*omega - u }
mode zero { der theta = omega; der omega = -g*sin(theta) - c*omega }
mode plus { der theta = omega; der omega = -g*sin(theta) - c*omega + u }
lyapunov common quadratic { M = [[7, 1], [1, 1]] }
sampling 0.05
precision epsilon auto
domain [-0.6, 0.6] x [-1.5, 1.5]
avoid  [-0.25, 0.25] x [-0.6, 0.6]
