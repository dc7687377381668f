# A CG element over a background plate, the way a compositor puts them together:
#
#   Comp = Object over (Shadow over Plate)
#
#   ./build/bin/comp examples/05-shadow/shadow.comp -o shadow.png
#
# Object is the lit, textured cube alone (premultiplied, transparent around it). Shadow is
# black with alpha = the light the cube takes away from the floor (the shadow pass of the
# Floor, which stands in for the plate's ground), so "Shadow over Plate" darkens the plate
# where the cube's shadow falls. The plate here is rendered too (a tiled floor and a wall);
# in a real shot it would be the photographed background, bound on the command line:
#   comp shadow.comp Plate=plate.exr ... (and remove the Plate statement).
Object = render("shadow.json", objects=["Box"])
Shadow = render("shadow.json", pass="shadow", objects=["Floor"])
Plate  = render("shadow.json", objects=["Ground", "Wall"])

Comp = Object over (Shadow over Plate)
