# expect: E214
D = A over B over C
t = 0.5
