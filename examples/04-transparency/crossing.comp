# Where sorting whole objects fails: CrossingCube (transparent, alpha 0.5) passes through
# Rectangle1 (alpha 0.8). No back-to-front order of the two objects is right: sorted draws
# one entirely over the other, while order independent sorts each sample's fragments, so
# the part of the cube behind the rectangle is seen through it and the part in front covers it.
#
#   ./build/bin/comp examples/04-transparency/crossing.comp \
#       --save OrderIndependent=crossing-order-independent.png -o crossing-sorted.png
Sorted           = render("sorted.json", objects=["Rectangle2", "Rectangle1", "CrossingCube", "Rectangle0"])
OrderIndependent = render("order-independent.json", objects=["Rectangle2", "Rectangle1", "CrossingCube", "Rectangle0"])
Sorted
