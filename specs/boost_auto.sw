// The boost DC-DC converter of Girard, Pola, Tabuada, Sec. 5.1, with the certificate found by the
// compiler (`auto`, semidefinite programming; build with `--features sdp`) instead of the paper's M.
// The precision is the paper's ε = 0.026; the search maximises (1 − e^{−κτs})·α/γ, so the lattice
// for this ε is coarser than with the paper's M (ε/η ≈ 145).
// Parameters in per unit from Beccuti et al. (2005); the second state is v = 5·v_c, the
// paper's rescaling for a better-conditioned certificate.
// Goal: keep the converter in [1.3, 1.7] × [5.7, 5.8] (the paper's I').
system boost_auto

const xc = 70
const xl = 3
const rc = 0.005
const rl = 0.05
const r0 = 1
const vs = 1

state i_l, v

mode 1 {   // switch open
  der i_l = -rl/xl*i_l + vs/xl
  der v   = -1/(xc*(r0 + rc))*v
}
mode 2 {   // switch closed
  der i_l = -(rl + r0*rc/(r0 + rc))/xl*i_l - r0/(r0 + rc)/xl/5*v + vs/xl
  der v   = 5*r0/(r0 + rc)/xc*i_l - 1/(xc*(r0 + rc))*v
}

lyapunov common quadratic auto

sampling 0.5
precision epsilon = 0.026

domain [1.3, 1.7] x [5.7, 5.8]
safe   [1.3, 1.7] x [5.7, 5.8]
