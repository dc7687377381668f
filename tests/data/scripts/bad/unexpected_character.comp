# expect: E101
D = A @ B
