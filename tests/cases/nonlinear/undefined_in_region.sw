// √h with a level that can reach 0 within one sampling period: the region R the plant can visit
// (the domain inflated by ε and by one period of motion) reaches below 0, where sqrt is
// undefined. The diagnostic points at the sub-expression.
system tank
state h
mode fill { der h = 1 - sqrt(h) }
mode drain { der h = -sqrt(h) }
lyapunov common quadratic { M = [[1]] }
sampling 0.5
precision epsilon = 0.2
domain [0.3, 2]
