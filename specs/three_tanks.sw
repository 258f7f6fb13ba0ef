// Three tanks in a cascade with Torricelli outflow, ḣ₁ = q − √h₁, ḣ₂ = √h₁ − √h₂,
// ḣ₃ = √h₂ − √h₃ (specs/tanks.sw's normalized units), and a pump with two speeds whose
// equilibria, (4, 4, 4) for q = 2 and (1.69, 1.69, 1.69) for q = 1.3, lie on either side of the
// band [2.2, 3.3]³ that every level must stay in: a 3-state nonlinear plant that the controller
// must keep switching (issue 29). 474 552 lattice points.
//
// The Jacobian is lower triangular with −1/(2√h_i) on the diagonal: it contracts in a metric
// that weighs the lower tanks less (M = diag(1, 0.5, 0.25)) wherever the levels are positive,
// which the validated reach tubes of one period prove on the region R (docs/theory.md, "The
// reach tube").
system three_tanks

state h1 "level of tank 1 [dm]", h2 "level of tank 2 [dm]", h3 "level of tank 3 [dm]"

mode fill {
  der h1 = 2 - sqrt(h1)
  der h2 = sqrt(h1) - sqrt(h2)
  der h3 = sqrt(h2) - sqrt(h3)
}
mode low {
  der h1 = 1.3 - sqrt(h1)
  der h2 = sqrt(h1) - sqrt(h2)
  der h3 = sqrt(h2) - sqrt(h3)
}

lyapunov common quadratic { M = [[1, 0, 0], [0, 0.5, 0], [0, 0, 0.25]] }

sampling 0.5
precision epsilon = 0.6

domain [2, 3.5] x [2, 3.5] x [2, 3.5]
safe   [2.2, 3.3] x [2.2, 3.3] x [2.2, 3.3]
