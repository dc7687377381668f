# expect: E206
D = A + B + C
