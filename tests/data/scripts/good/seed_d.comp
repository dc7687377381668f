# Porter & Duff: D = (A in C) over B
D = (A in C) over B
