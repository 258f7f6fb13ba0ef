// `guarantee plant` on cells (between samples): not yet.
state x
mode right { der x = 1 }
mode left { der x = -1 }
sampling 0.1
precision cells = [0.1]
domain [0, 1]
guarantee plant
