# expect: E107
D = darken(A 0.5) over B over C
