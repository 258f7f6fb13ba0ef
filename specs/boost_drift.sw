// The boost DC-DC converter of specs/boost.sw (the paper's Sec. 5.1, its lattice η = 1/(4000√2),
// 642 001 points) with a drifting supply voltage and a sensor error (issue 30): vs varies by
// ±0.0009 p.u. around 1 (a disturbance ±0.0003 on vs/xl, the input term of i_l in both modes)
// and both measurements are off by up to 0.001. The precision is relaxed from the paper's 0.026
// to 0.05, which pays for the drift: `swc check` prints each mode's effect and the largest
// drift this ε admits (1.1 times the one written).
// Parameters in per unit from Beccuti et al. (2005); the second state is v = 5·v_c, the
// paper's rescaling for a better-conditioned certificate. M is the paper's common certificate.
// Goal: keep the converter in [1.3, 1.7] × [5.7, 5.8] (the paper's I').
system boost_drift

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
precision eta = 1/(4000*sqrt(2)), epsilon = 0.05

disturbance [-0.0003, 0.0003] x [0, 0]   // vs/xl drifts; v is not disturbed
measurement error [0.001, 0.001]

domain [1.3, 1.7] x [5.7, 5.8]
safe   [1.3, 1.7] x [5.7, 5.8]
