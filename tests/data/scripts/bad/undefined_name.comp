# expect: E201
D = A over Plannet over B over C
