# expect: E105
D = (A in C over B
