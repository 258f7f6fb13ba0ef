// `auto`: the certificate is found by the SDP search with the `sdp` feature; without it, a clear error.
system small
const k = 2
state x, y
mode 1 { der x = -x + 1; der y = -k*y }
mode 2 { A = [[-1, 0.5], [-0.5, -1]]; b = [0, 1] }
lyapunov common quadratic auto
sampling 0.5
precision epsilon = 0.5
domain [-2, 2] x [-2, 2]
safe [-1.5, 1.5] x [-1.5, 1.5]
