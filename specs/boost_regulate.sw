// The boost DC-DC converter of specs/boost.sw (Girard, Pola, Tabuada, Sec. 5.1, same dynamics,
// certificate and precision), regulated: bring the converter into a band and keep it there
// (reach-and-stay), never leaving the paper's safe set [1.3, 1.7] × [5.7, 5.8] on the way.
//
// The band is one the converter can be held in at this precision and sampling period: narrower
// ones, e.g. the [1.45, 1.55] × [5.74, 5.78] one might try first, or this one with i_l kept
// above 1.35 or v within [5.72, 5.77], have no controlled-invariant part here (swc synth then
// reports 0 winning states). `swc synth` reports the invariant part it found (46 067 states).
system boost_regulate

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
stay   [1.3, 1.55] x [5.72, 5.78]
