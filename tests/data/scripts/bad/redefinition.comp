# expect: E203
D = A over B
D = D over C
