# expect: E102
D = load("plate.exr)
