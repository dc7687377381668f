# expect: E201
X = A over Q
Y = darken(B, 2, 3)
Z = C over )
W = dissolve(A, 7)
