#!/usr/bin/env bash
# Writes the labelled contact sheet for docs/examples.md: runs operators.comp, then writes
# each cell's expression under it with oiiotool --text (OpenImageIO's command-line tool,
# Debian package openimageio-tools). comp computes every pixel of the sheet; oiiotool only
# draws the labels.
#
#   examples/01-operators/label.sh build/bin/comp docs/images/01-operators.png
set -euo pipefail
comp=${1:?usage: label.sh COMP_EXE OUTPUT.png}
output=${2:?usage: label.sh COMP_EXE OUTPUT.png}
here=$(cd "$(dirname "$0")" && pwd)
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

"$comp" "$here/operators.comp" -o "$tmp/sheet.png"
size=$(oiiotool --info "$tmp/sheet.png" | sed -n "s/.*: *\([0-9][0-9]*\) x .*/\1/p")
cell=$((size / 4))
# oiiotool has no default font here: take one from fontconfig (or $LABEL_FONT).
font=${LABEL_FONT:-$(fc-match -f '%{file}' 'DejaVu Sans' 2>/dev/null || true)}
labels=("clear(A, B)" "src(A, B)" "dst(A, B)" "A over B"
        "A under B" "A in B" "dst_in(A, B)" "A out B"
        "dst_out(A, B)" "A atop B" "dst_atop(A, B)" "A xor B"
        "A plus B" "darken(A,.5) over B" "dissolve(A,.5) over B" "opaque(A,.5) over B")
args=()
for k in "${!labels[@]}"; do
  x=$(( (k % 4) * cell + cell / 2 ))
  y=$(( (k / 4) * cell + cell - cell / 16 ))
  label=${labels[$k]}
  points=$((cell / 9)); [ ${#label} -gt 14 ] && points=$((cell / 12))
  args+=(--text:x=$x:y=$y:xalign=center:font=$font:size=$points:color=0,0,0 "$label")
done
oiiotool "$tmp/sheet.png" "${args[@]}" -o "$output"
