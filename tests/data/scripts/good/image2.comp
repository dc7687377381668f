Image2 = (A plus (B out C)) over darken(C, .8) over B
