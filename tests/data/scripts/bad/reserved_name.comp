# expect: E204
darken = A over B over C
