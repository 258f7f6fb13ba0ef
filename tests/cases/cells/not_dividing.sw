// Cells must cover the domain exactly: 0.3 does not divide the extent 1 of x.
state x, y
mode go { der x = y; der y = -x }
sampling 0.1
precision cells = [0.3, 0.25]
domain [0, 1] x [0, 1]
