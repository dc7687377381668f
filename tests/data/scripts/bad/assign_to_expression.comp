# expect: E108
A over B = C
