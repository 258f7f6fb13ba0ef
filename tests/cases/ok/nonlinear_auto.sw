// `lyapunov … auto` with a nonlinear mode beside an affine one: the search writes one decay LMI
// per vertex matrix of the nonlinear mode's interval Jacobian on the cells of R (issue 29,
// item 3), and the M it finds is then proven on R like a given one. ε is given, so R does not
// depend on M and one round of search and check does.
system pendulum
state theta, omega
mode push { der theta = omega; der omega = -9.81*sin(theta) - 2*omega + 2 }
mode free { A = [[0, 1], [-9.81, -2]]; b = [0, 0] }
lyapunov common quadratic auto
sampling 0.1
precision epsilon = 0.1
domain [-0.5, 0.5] x [-1, 1]
