system s
state x "abc, y
mode 1 { der x = -x }
