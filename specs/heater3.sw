// Three rooms in a row of a building, each coupled to the other two, losing heat to the outside;
// one heater may be switched on at a time (CoSyMA's heater example, in °C and minutes).
system heater3
const alpha = 0.05   // conduction between rooms
const beta  = 0.005  // loss to the outside, at te
const gamma = 0.01   // heater power, at th
const te = 10
const th = 50
state t1 "room 1 [°C]", t2 "room 2 [°C]", t3 "room 3 [°C]"
mode h1 {
  der t1 = alpha*(t2 - t1) + alpha*(t3 - t1) + beta*(te - t1) + gamma*(th - t1)
  der t2 = alpha*(t1 - t2) + alpha*(t3 - t2) + beta*(te - t2)
  der t3 = alpha*(t1 - t3) + alpha*(t2 - t3) + beta*(te - t3)
}
mode h2 {
  der t1 = alpha*(t2 - t1) + alpha*(t3 - t1) + beta*(te - t1)
  der t2 = alpha*(t1 - t2) + alpha*(t3 - t2) + beta*(te - t2) + gamma*(th - t2)
  der t3 = alpha*(t1 - t3) + alpha*(t2 - t3) + beta*(te - t3)
}
mode h3 {
  der t1 = alpha*(t2 - t1) + alpha*(t3 - t1) + beta*(te - t1)
  der t2 = alpha*(t1 - t2) + alpha*(t3 - t2) + beta*(te - t2)
  der t3 = alpha*(t1 - t3) + alpha*(t2 - t3) + beta*(te - t3) + gamma*(th - t3)
}
mode off {
  der t1 = alpha*(t2 - t1) + alpha*(t3 - t1) + beta*(te - t1)
  der t2 = alpha*(t1 - t2) + alpha*(t3 - t2) + beta*(te - t2)
  der t3 = alpha*(t1 - t3) + alpha*(t2 - t3) + beta*(te - t3)
}
lyapunov common quadratic { M = [[1, 0, 0], [0, 1, 0], [0, 0, 1]] }
sampling 10
precision eta = 0.025
domain [19.5, 22.5] x [19.5, 22.5] x [19.5, 22.5]
safe   [20, 22] x [20, 22] x [20, 22]
