# Every operator of comp on the same two layers: a 4x4 contact sheet, one cell per operator,
# shown over a grey checkerboard so that what is transparent shows.
#
#   ./build/bin/comp examples/01-operators/operators.comp -o operators.png
#
# A is a red disc (alpha 0.8) and B a blue square (alpha 0.7), drawn in every cell. Operators
# work pixel by pixel, so each cell's result is computed over the whole sheet and then cut
# to its cell with 'in': the cell's matte is 1 inside the cell and 0 outside.
A     = render("a.json")
B     = render("b.json")
Paper = render("cells.json", objects=["Paper"])

Sheet =
  (clear(A, B) in render("cells.json", objects=["clear"])) plus
  (src(A, B) in render("cells.json", objects=["src"])) plus
  (dst(A, B) in render("cells.json", objects=["dst"])) plus
  ((A over B) in render("cells.json", objects=["over"])) plus
  ((A under B) in render("cells.json", objects=["under"])) plus
  ((A in B) in render("cells.json", objects=["in"])) plus
  (dst_in(A, B) in render("cells.json", objects=["dst_in"])) plus
  ((A out B) in render("cells.json", objects=["out"])) plus
  (dst_out(A, B) in render("cells.json", objects=["dst_out"])) plus
  ((A atop B) in render("cells.json", objects=["atop"])) plus
  (dst_atop(A, B) in render("cells.json", objects=["dst_atop"])) plus
  ((A xor B) in render("cells.json", objects=["xor"])) plus
  ((A plus B) in render("cells.json", objects=["plus"])) plus
  ((darken(A, .5) over B) in render("cells.json", objects=["darken"])) plus
  ((dissolve(A, .5) over B) in render("cells.json", objects=["dissolve"])) plus
  ((opaque(A, .5) over B) in render("cells.json", objects=["opaque"]))

Sheet over Paper
