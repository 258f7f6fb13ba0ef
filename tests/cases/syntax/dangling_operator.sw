// An expression that ends in an operator.
state x
mode 1 { der x = -x + }
