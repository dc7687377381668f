# expect: E101
D = A over ÿþ B
