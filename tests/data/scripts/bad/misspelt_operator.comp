# expect: E106
D = A ovre B
