# expect: E104
D = A over

