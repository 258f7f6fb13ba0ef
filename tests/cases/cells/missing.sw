// No certificate and no precision: the abstraction on cells needs the widths of its cells.
state x, y
mode go { der x = y; der y = 0 }
sampling 0.1
domain [0, 1] x [0, 1]
