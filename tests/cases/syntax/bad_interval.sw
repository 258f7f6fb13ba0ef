// An interval with one bound.
state x
domain [0] x [1, 2]
