// No certificate, but ε: the lattice abstraction needs a certificate.
state x, y
mode go { der x = y; der y = 0 }
sampling 0.1
precision epsilon = 0.1
domain [0, 1] x [0, 1]
