# expect: E202
D = dissolv(A, 0.5) over B over C
