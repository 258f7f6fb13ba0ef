// The two-mode system of Girard, Pola, Tabuada, Sec. 5.2: both modes are stable, but some
// switching signals make it unstable, so no common certificate exists. Each mode has its own,
// V_p(x,y) = √((x−y)ᵀM_p(x−y)), with μ = √2 and κ = 0.25, and Thm 4.2 applies with the dwell
// time τd = 2 > ln μ / κ ≈ 1.386. η = 1/(100√2) gives ε ≈ 0.333 and 7 696 008 symbolic states.
// Goal: stay in [-6, 6] × [-4, 4] while avoiding [-1.5, 1.5] × [-1, 1], which contains both
// modes' equilibria (the paper's Figs. 4 and 5).
system two_modes

state x1, x2

mode 1 {
  A = [[-0.25, 1], [-2, -0.25]]
  b = [-0.25, -2]
}
mode 2 {
  A = [[-0.25, 2], [-1, -0.25]]
  b = [0.25, 1]
}

lyapunov multiple quadratic {
  M[1] = [[2, 0], [0, 1]]
  M[2] = [[1, 0], [0, 2]]
}

sampling 0.5
dwell 2
precision eta = 1/(100*sqrt(2))

domain [-6, 6] x [-4, 4]
avoid  [-1.5, 1.5] x [-1, 1]
