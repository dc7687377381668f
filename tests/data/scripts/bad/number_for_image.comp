# expect: E206
t = 0.5
D = t over A over B over C
