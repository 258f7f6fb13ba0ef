// `guarantee plant` on cells with a reach-and-stay target: the target is checked at sampling
// instants only, so the promise between samples after the arrival is not available (yet).
state x
mode right { der x = 1 }
mode left { der x = -1 }
sampling 0.1
precision cells = [0.1]
domain [0, 1]
stay [0.4, 0.6]
guarantee plant
