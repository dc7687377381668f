# The lecture's blending demo, composited back to front and front to back.
#
#   ./build/bin/comp examples/02-blending/blending.comp -o blending.png
#   ./build/bin/comp examples/02-blending/blending.comp -o split.exr --data-type float \
#       --save BackToFront=back-to-front.exr --save FrontToBack=front-to-back.exr
#
# Each rectangle is its own layer (premultiplied by the renderer: straight colour in the
# scene, (a*C, a) out).
Grey   = render("blending.json", objects=["Grey"])
Cross  = render("blending.json", objects=["CrossH", "CrossV"])
Blue   = render("blending.json", objects=["Blue"])
Red    = render("blending.json", objects=["Red"])
Yellow = render("blending.json", objects=["Yellow"])

# Front to back, the OpenGL way with glBlendFunc(GL_ONE_MINUS_DST_ALPHA, GL_ONE): each new,
# farther layer goes under what is already there. "X under D" is D over X.
F1 = Red under Yellow
F2 = Blue under F1
F3 = Cross under F2
FrontToBack = Grey under F3

# Back to front with glBlendFunc(GL_ONE, GL_ONE_MINUS_SRC_ALPHA): each new, nearer layer
# goes over what is already there.
B1 = Cross over Grey
B2 = Blue over B1
B3 = Red over B2
BackToFront = Yellow over B3

# Over is associative, so both orders give the same premultiplied picture (up to float
# rounding; tests/examples_test.cpp checks the bound). The result shows back to front on the
# left half and front to back on the right: no seam. --save either one to compare them whole.
(BackToFront in render("blending.json", objects=["LeftHalf"])) plus
  (FrontToBack in render("blending.json", objects=["RightHalf"]))
