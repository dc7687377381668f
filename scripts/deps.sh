#!/usr/bin/env bash
# Installs what comp needs to build and test on Debian 12 (bookworm), using only Debian's
# packages. Does nothing when everything is already there; uses sudo when not root.
set -euo pipefail

packages=(
  build-essential cmake pkg-config
  libopenimageio-dev libopencolorio-dev libopenexr-dev libimath-dev
  libspng-dev libjpeg62-turbo-dev libturbojpeg0-dev libdeflate-dev libisal-dev
  libtbb-dev libcli11-dev nlohmann-json3-dev libtinyobjloader-dev
  libgtest-dev googletest
  clang libclang-rt-14-dev  # tests/fuzz/smoke.sh: the libFuzzer targets need clang
  python3-dev pybind11-dev python3-numpy
)
# Extra packages for a caller who wants them, e.g. the benchmark's peers (libosmesa6-dev:
# Mesa's llvmpipe, raster_bench's OpenGL peer, never linked by libcomp):
#   scripts/deps.sh openimageio-tools libvips-tools gnuplot-nox libosmesa6-dev python3-openimageio
packages+=("$@")

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done

sudo=""
[ "$(id -u)" -eq 0 ] || sudo="sudo"
if [ ${#missing[@]} -gt 0 ]; then
  echo "comp: installing ${missing[*]}" >&2
  $sudo apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq --no-install-recommends "${missing[@]}" >&2
fi

# Optional: a single-node Slurm cluster for tests/slurm_test (docs/farm.md). A failure here
# does not fail the script: the test then says it is skipped, and why.
optional=(slurmctld slurmd slurm-client munge)
missing=()
for p in "${optional[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  echo "comp: installing ${missing[*]} (optional: the Slurm test)" >&2
  { $sudo apt-get update -qq &&
    DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq --no-install-recommends "${missing[@]}" >&2; } ||
    echo "comp: could not install ${missing[*]}; the Slurm test will be skipped" >&2
fi
