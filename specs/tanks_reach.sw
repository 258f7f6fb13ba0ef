// Two tanks in series with Torricelli outflow (specs/tanks.sw's model, ḣ₁ = q − √h₁,
// ḣ₂ = √h₁ − √h₂), a pump with two speeds (q = 2: equilibrium (4, 4); q = 1.3: (1.69, 1.69)),
// sampled every 2 time units, as slow process plants are: bring both levels into [2.5, 3]
// while keeping them in [1.6, 3.9].
//
// Over a period the levels move by up to about 0.8, and √ has no value below 0: with the speed
// bound the region R reached below h = 0 and the spec was refused (`undefined_in_region`),
// although no level goes below 1.4. The validated reach tubes (docs/theory.md, "The reach
// tube") enclose what the plant can reach, and √ is proven defined there (issue 29).
system tanks_reach

state h1 "level of tank 1 [dm]", h2 "level of tank 2 [dm]"

mode fill {
  der h1 = 2 - sqrt(h1)
  der h2 = sqrt(h1) - sqrt(h2)
}
mode low {
  der h1 = 1.3 - sqrt(h1)
  der h2 = sqrt(h1) - sqrt(h2)
}

lyapunov common quadratic { M = [[1, 0], [0, 1]] }

sampling 2
precision eta = 0.005

domain [1.5, 4] x [1.5, 4]
safe   [1.6, 3.9] x [1.6, 3.9]
reach  [2.5, 3] x [2.5, 3]
