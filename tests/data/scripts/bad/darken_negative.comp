# expect: E209
D = darken(A, -0.2) over B over C
