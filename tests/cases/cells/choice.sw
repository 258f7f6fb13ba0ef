// An over-approximation has successors no trajectory reaches: `choice` is refused.
state x
mode right { der x = 1 }
mode left { der x = -1 }
lyapunov none
sampling 0.1
precision cells = [0.1]
domain [0, 1]
semantics choice
