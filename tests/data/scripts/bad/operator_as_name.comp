# expect: E204
over = A over B over C
