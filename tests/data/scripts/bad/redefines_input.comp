# expect: E203
A = B over C
A
