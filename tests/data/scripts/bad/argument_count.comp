# expect: E205
D = over(A, B, C)
