#!/usr/bin/env bash
# Installs what comp needs to build and test on Debian 12 (bookworm), using only Debian's
# packages. Does nothing when everything is already there; uses sudo when not root.
set -euo pipefail

packages=(
  build-essential cmake pkg-config
  libopenimageio-dev libopencolorio-dev libopenexr-dev libimath-dev
  libspng-dev libturbojpeg0-dev
  libtbb-dev libcli11-dev nlohmann-json3-dev libtinyobjloader-dev
  libgtest-dev googletest
)
# Extra packages for a caller who wants them, e.g. the benchmark's peers:
#   scripts/deps.sh openimageio-tools libvips-tools gnuplot-nox
packages+=("$@")

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
[ ${#missing[@]} -eq 0 ] && exit 0

sudo=""
[ "$(id -u)" -eq 0 ] || sudo="sudo"
echo "comp: installing ${missing[*]}" >&2
$sudo apt-get update -qq
DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq --no-install-recommends "${missing[@]}" >&2
