// The paper's DC-DC boost converter (specs/boost.sw) without its certificate: the
// over-approximating abstraction on cells of width 1/4000 (the certified lattice's spacing),
// 1 600 × 400 cells on the paper's box. Compare the winning set with specs/boost.sw's
// (bench/cells.md): the bisimilar abstraction needs the certificate; this one needs none, and
// over-approximates.
system boost_cells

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

lyapunov none
sampling 0.5
precision cells = [0.00025, 0.00025]

domain [1.3, 1.7] x [5.7, 5.8]
