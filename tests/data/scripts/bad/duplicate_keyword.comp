# expect: E208
D = load("a.exr", colorspace="sRGB", colorspace="linear") over A over B over C
