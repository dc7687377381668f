# expect: E206
D = dissolve(A, B) over C
