# Deep compositing of rendered layers (docs/deep.md). CrossingCube (alpha 0.5) passes
# through Rectangle (alpha 0.8): no order of the two flat layers is right, since each is
# partly in front of the other. Rendered separately as deep passes (every fragment kept with
# its depth), merged and flattened, they are what rendering both together gives; then the
# pair is held out by a deep Plate layer that passes through the cube.
#
#   ./build/bin/comp examples/09-deep/deep.comp --save Together=together.exr \
#       --save FlatOver=flat-over.exr --save FlatUnder=flat-under.exr --save Merged=merged.exr -o held-out.exr
Rect  = render("deep.json", pass="deep", objects=["Rectangle1"])
Cube  = render("deep.json", pass="deep", objects=["CrossingCube"])
Plate = render("deep.json", pass="deep", objects=["Plate"])

Together  = render("deep.json", objects=["Rectangle1", "CrossingCube"])  # one render: the reference
FlatOver  = flatten(Rect) over flatten(Cube)   # flat layers: the rectangle wholly in front...
FlatUnder = flatten(Cube) over flatten(Rect)   # ...or the cube wholly in front: both wrong
Merged    = flatten(Rect over Cube)            # deep merge: each sample where its depth puts it

# The deep holdout: the two objects without what the plate hides of them, ready to go over
# the plate (flatten(Plate) here; a live-action plate in a shot).
HeldOut = flatten((Rect over Cube) out Plate)
HeldOut over flatten(Plate)
