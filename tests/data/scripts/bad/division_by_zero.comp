# expect: E211
t = 1 / (1 - 1)
D = dissolve(A, t) over B over C
