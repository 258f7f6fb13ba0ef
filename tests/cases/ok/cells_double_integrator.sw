// A double integrator with a force on a grid (no certificate: it is not stable), kept in a box
// by the abstraction on cells; the modes are affine, so the enclosures use the exact flow.
system double_integrator
state p "position", v "velocity"
input f in [-1, 1] step 0.5
mode push(f) {
  der p = v
  der v = f
}
sampling 0.2
precision cells = [0.05, 0.05]
domain [-1, 1] x [-1, 1]
