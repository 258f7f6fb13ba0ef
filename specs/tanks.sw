// Two tanks in series with Torricelli outflow, filled by a pump with two speeds and drained
// through a valve, with per-mode certificates and a dwell time that protects the pump. The model
// is the cascade of Johansson's quadruple-tank process (K. H. Johansson, "The quadruple-tank
// process", IEEE Trans. Control Syst. Technol. 8(3), 2000): A·ḣ = −a·√(2g·h) + inflow, in
// normalized units (levels in dm, time in units of A/(a·√(2g)), outflow coefficient 1):
//
//   ḣ₁ = q − √h₁,   ḣ₂ = √h₁ − k·√h₂,
//
// with q = 2 (fill), q = 1.3 (low) or q = 0 and the lower tank's valve opened to k = 2 (drain).
// Goal: keep both levels in [2, 3.5]. fill's equilibrium (4, 4) lies above the box, low's
// (1.69, 1.69) below it: the pump must switch, at most once every 3.2 time units.
//
// The Jacobian is [[−1/(2√h₁), 0], [1/(2√h₁), −k/(2√h₂)]]: it contracts in diag(1, w) when
// w < 4k·√h₁/√h₂ on the region R the plant can visit (the domain inflated by ε and by one
// sampling period of motion), so the drain mode gets its own metric, and μ = √1.25 > 1 makes
// this a Thm 4.2 system. √ needs h > 0 on R, which swc proves.
system tanks

state h1 "level of tank 1 [dm]", h2 "level of tank 2 [dm]"

mode fill {
  der h1 = 2 - sqrt(h1)
  der h2 = sqrt(h1) - sqrt(h2)
}
mode low {
  der h1 = 1.3 - sqrt(h1)
  der h2 = sqrt(h1) - sqrt(h2)
}
mode drain {
  der h1 = -sqrt(h1)
  der h2 = sqrt(h1) - 2*sqrt(h2)
}

lyapunov multiple quadratic {
  M[fill]  = [[1, 0], [0, 1]]
  M[low]   = [[1, 0], [0, 1]]
  M[drain] = [[1, 0], [0, 1.25]]
}

sampling 0.4
dwell 3.2
precision epsilon = 0.2

domain [2, 3.5] x [2, 3.5]
