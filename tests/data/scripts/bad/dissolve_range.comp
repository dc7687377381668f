# expect: E209
D = dissolve(A, 1.5) over B over C
