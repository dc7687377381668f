# expect: E104
D = (A in C) over )
