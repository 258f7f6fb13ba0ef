// An input with a step of 0, and a mode over an undeclared input.
state x
input v in [-1, 1] step 0
mode go(v) { der x = v }
mode turn(u) { der x = u }
sampling 0.1
precision cells = [0.1]
domain [0, 1]
