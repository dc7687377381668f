# expect: E207
D = load("a.exr", colourspace="sRGB") over A over B over C
