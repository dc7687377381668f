# Porter & Duff's Image2 ("Compositing Digital Images", 1984), every layer rendered by comp.
#
#   ./build/bin/comp examples/03-planet/planet.comp -o planet.png
#
# Scene paths are relative to this script's folder. The three scene files share one camera,
# so the four layers line up and share one frame.
Planet = render("planet.json", objects=["Planet"])           # a lit, textured sphere
Stars  = render("planet.json", objects=["Space", "Stars"])   # a star field on a dark backdrop
FFire  = render("fire-front.json")                           # flames in front of the planet
BFire  = render("fire-back.json")                            # flares behind it, past its rim

# The fires are premultiplied colour with alpha near 0: they add light rather than cover.
# BFire out Planet keeps only the part of the back fire that the planet does not hide.
Image2 = (FFire plus (BFire out Planet)) over darken(Planet, .8) over Stars
