// A nonlinear spec with only η given: the region R depends on ε, which depends on κ proven on R.
// swc guesses ε, builds R for it, and accepts once the ε the theorem needs is at most the guess
// (docs/theory.md, "Nonlinear modes", ε and R).
system pendulum_eta
state theta, omega
mode push { der theta = omega; der omega = -9.81*sin(theta) - 2*omega + 2 }
mode free { der theta = omega; der omega = -9.81*sin(theta) - 2*omega }
lyapunov common quadratic { M = [[7, 1], [1, 1]] }
sampling 0.1
precision eta = 0.004
domain [-0.4, 0.4] x [-1, 1]
