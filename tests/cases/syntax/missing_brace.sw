// A mode whose body is not closed.
state x
mode 1 { der x = -x
sampling 0.5
