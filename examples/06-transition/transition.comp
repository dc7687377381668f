# A dissolve from shot D to shot S over 48 frames (Porter & Duff's transition):
#
#   O = dissolve(S, t) plus dissolve(D, 1 - t),   t = (frame - 1) / 47
#
#   mkdir -p out && ./build/bin/comp examples/06-transition/transition.comp --frames 1-48 -o out/transition.####.png
#
# Frame 1 is D (t = 0), frame 48 is S (t = 1). The two shots are rendered once for the
# whole sequence; each frame is one pass of the dissolve.
S = render("transition.json", objects=["Sphere", "BackdropS"])
D = render("transition.json", objects=["Cone", "BackdropD"])
t = (frame - 1) / 47
dissolve(S, t) plus dissolve(D, 1 - t)
