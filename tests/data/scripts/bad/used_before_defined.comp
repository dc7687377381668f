# expect: E201
D = E over A
E = B over C
D
