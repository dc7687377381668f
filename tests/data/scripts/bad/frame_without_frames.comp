# expect: E210
t = (frame - 1) / 47
D = dissolve(A, t) plus dissolve(B, 1 - t) over C
