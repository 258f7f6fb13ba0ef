// A tank drained through √h, sampled every 2 time units: from levels near 0.04 the tank runs
// dry within the period (h(t) = (√h₀ − t/2)²), where √ has no value below 0 and no bounded
// derivative at 0. The reach tubes say from which part of the domain the plant gets there
// (issue 29, item 1).
system tank
state h
mode drain { der h = -sqrt(h) }
lyapunov common quadratic { M = [[1]] }
sampling 2
precision epsilon = 0.01
domain [0.05, 2]
