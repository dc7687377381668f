# numbers
k = 2 * (0.5 - 0.25)   # 0.5
phi = k + .3
O = dissolve(A, k) plus dissolve(B, 1 - k)
darken(O, phi) over opaque(C, 1e-1 * 5)
