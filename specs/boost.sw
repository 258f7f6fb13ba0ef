// The boost DC-DC converter of Girard, Pola, Tabuada, Sec. 5.1, at the fine precision:
// η = 1/(4000√2), so ε ≈ 0.026 and the lattice has 642 001 points (the paper's Fig. 3).
// Parameters in per unit from Beccuti et al. (2005); the second state is v = 5·v_c, the
// paper's rescaling for a better-conditioned certificate. M is the paper's common certificate.
// Goal: keep the converter in [1.3, 1.7] × [5.7, 5.8] (the paper's I').
system boost

const xc = 70
const xl = 3
const rc = 0.005
const rl = 0.05
const r0 = 1
const vs = 1

state i_l "inductor current i_l [p.u.]", v "output voltage v = 5·v_c [p.u.]"

mode 1 {   // switch open
  der i_l = -rl/xl*i_l + vs/xl
  der v   = -1/(xc*(r0 + rc))*v
}
mode 2 {   // switch closed
  der i_l = -(rl + r0*rc/(r0 + rc))/xl*i_l - r0/(r0 + rc)/xl/5*v + vs/xl
  der v   = 5*r0/(r0 + rc)/xc*i_l - 1/(xc*(r0 + rc))*v
}

lyapunov common quadratic { M = [[1.0224, 0.0084], [0.0084, 1.0031]] }

sampling 0.5
precision eta = 1/(4000*sqrt(2))

domain [1.3, 1.7] x [5.7, 5.8]
safe   [1.3, 1.7] x [5.7, 5.8]
