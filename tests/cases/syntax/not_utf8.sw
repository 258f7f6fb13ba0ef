// Latin-1 bytes, not UTF-8: café
state x
