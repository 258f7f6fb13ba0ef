// A statement keyword that does not exist.
state x
modes 1 { der x = -x }
