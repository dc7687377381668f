# expect: E103
D = dissolve(A, 0.5.5)
