# expect: E213
D = load(colorspace="sRGB", "a.exr") over A over B over C
