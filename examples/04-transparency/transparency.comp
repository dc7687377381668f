# The lecture's transparent rectangles and transparent cube, rendered twice: transparent
# objects sorted back to front (whole objects, the cube's far faces first, as the lecture's
# OpenGL program draws them), and order independent (every fragment of a sample sorted).
#
#   ./build/bin/comp examples/04-transparency/transparency.comp \
#       --save OrderIndependent=order-independent.png -o sorted.png
#
# Nothing here interpenetrates, so sorting whole objects is right and both agree (up to float
# rounding; tests/examples_test.cpp checks the bound). crossing.comp shows where they differ.
Sorted           = render("sorted.json", objects=["Rectangle2", "Rectangle1", "Cube", "Rectangle0"])
OrderIndependent = render("order-independent.json", objects=["Rectangle2", "Rectangle1", "Cube", "Rectangle0"])
Sorted
