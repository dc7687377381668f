#!/usr/bin/env bash
# Regenerates the pictures of docs/examples.md (docs/images/*.png) by running every example
# with comp. oiiotool (Debian package openimageio-tools) only lays them out: labels on the
# operator sheet, several outputs side by side, an absolute difference. Every pixel of every
# picture is computed by comp.
#
#   examples/make-doc-images.sh [COMP_EXE]      (default: build/bin/comp)
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
root=$(dirname "$here")
comp=$(realpath "${1:-$root/build/bin/comp}")
images=$root/docs/images
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
mkdir -p "$images"
cd "$root"

# Over a mid grey, so that what is transparent shows in a mosaic.
on_grey() { oiiotool "$1" --pattern constant:color=0.18,0.18,0.18,1 "$2" 4 --over -o "$3"; }

"$here/01-operators/label.sh" "$comp" "$images/01-operators.png"

"$comp" examples/02-blending/blending.comp -o "$images/02-blending.png"

"$comp" examples/03-planet/planet.comp -o "$images/03-planet.png"

"$comp" examples/04-transparency/transparency.comp --data-type float \
    --save OrderIndependent="$tmp/oit.exr" -o "$tmp/sorted.exr"
"$comp" examples/04-transparency/crossing.comp --data-type float \
    --save OrderIndependent="$tmp/crossing-oit.exr" -o "$tmp/crossing-sorted.exr"
oiiotool "$tmp/crossing-sorted.exr" "$tmp/crossing-oit.exr" --absdiff --mulc 4,4,4,0 --addc 0,0,0,1 \
    -o "$tmp/crossing-diff.exr"
oiiotool "$tmp/sorted.exr" "$tmp/crossing-sorted.exr" "$tmp/crossing-oit.exr" "$tmp/crossing-diff.exr" \
    --mosaic 4x1 --resize 1024x256 --colorconvert linear sRGB -d uint8 -o "$images/04-transparency.png"

"$comp" examples/05-shadow/shadow.comp --data-type float --save Object="$tmp/object.exr" \
    --save Shadow="$tmp/shadow.exr" --save Plate="$tmp/plate.exr" -o "$tmp/comp.exr"
size=$(oiiotool --info "$tmp/comp.exr" | sed -n "s/.*: *\([0-9][0-9]*\) x *\([0-9][0-9]*\),.*/\1x\2/p")
on_grey "$tmp/object.exr" "$size" "$tmp/object-grey.exr"
on_grey "$tmp/shadow.exr" "$size" "$tmp/shadow-grey.exr"
oiiotool "$tmp/object-grey.exr" "$tmp/shadow-grey.exr" "$tmp/plate.exr" "$tmp/comp.exr" \
    --mosaic 4x1 --resize 1024x192 --colorconvert linear sRGB -d uint8 -o "$images/05-shadow.png"
# comp's own PNG, as tests/examples_test.cpp (DocPicturesAreWhatCompMakes) checks it.
"$comp" examples/05-shadow/shadow.comp -o "$images/05-shadow-comp.png"

mkdir -p "$tmp/transition"
"$comp" examples/06-transition/transition.comp --frames 1-48 -o "$tmp/transition/t.####.png"
oiiotool "$tmp"/transition/t.{0001,0016,0032,0048}.png --mosaic 4x1 --resize 1024x171 \
    -o "$images/06-transition.png"
"$comp" examples/09-deep/deep.comp --data-type float --save FlatOver="$tmp/flat-over.exr" \
    --save FlatUnder="$tmp/flat-under.exr" --save Merged="$tmp/merged.exr" --save Together="$tmp/together.exr" \
    --save HeldOut="$tmp/held-out.exr" -o "$tmp/deep.exr"
for n in flat-over flat-under merged together held-out deep; do
    on_grey "$tmp/$n.exr" 512x512 "$tmp/$n-grey.exr"
    oiiotool "$tmp/$n-grey.exr" --cut 300x300+150+40 -o "$tmp/$n-cut.exr"  # where the objects are
done
oiiotool "$tmp"/{flat-over,flat-under,merged,together,held-out,deep}-cut.exr --mosaic 6x1 --resize 1536x256 \
    --colorconvert linear sRGB -d uint8 -o "$images/09-deep.png"
ls -l "$images"
