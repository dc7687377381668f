#!/bin/sh
# The one benchmark command (issue 5): speed next to error, comp against oiiotool and vips.
#
#     tests/bench/run.sh [--quick] [other comp_bench options, e.g. --reps 7 --threads 2]
#
# Run from anywhere; it works in the repository root. It installs missing peers (apt-get,
# through sudo when not root), builds comp and comp_bench in build-bench (or
# $COMP_BENCH_BUILD), generates every input itself in $COMP_BENCH_WORK (default
# $TMPDIR/comp-bench), runs everything and prints one table. A full run also writes the
# table to tests/bench/results.md and the plots to docs/bench-speed-error.png and (the
# rasterizer against llvmpipe, raster_plot.gp) docs/images/raster-speed-error.png; --quick
# (small sizes, under a minute) writes them to the work folder only.
set -eu
cd "$(dirname "$0")/../.."
root=$(pwd)
build=${COMP_BENCH_BUILD:-$root/build-bench}
work=${COMP_BENCH_WORK:-${TMPDIR:-/tmp}/comp-bench}
quick=0
for a in "$@"; do [ "$a" = "--quick" ] && quick=1; done

# ---- peers and tools ----
missing=""
command -v oiiotool >/dev/null 2>&1 || missing="$missing openimageio-tools"
command -v vips >/dev/null 2>&1 || missing="$missing libvips-tools"
command -v gnuplot >/dev/null 2>&1 || missing="$missing gnuplot-nox"
pkg-config --exists osmesa 2>/dev/null || missing="$missing libosmesa6-dev"
[ -x /usr/bin/time ] || missing="$missing time"
if [ -n "$missing" ]; then
    sudo=""
    [ "$(id -u)" -eq 0 ] || sudo=sudo
    echo "run.sh: installing$missing" >&2
    # shellcheck disable=SC2086
    DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y $missing >&2 ||
        { $sudo apt-get update >&2 && DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y $missing >&2; }
fi

# ---- build (incremental; a stale but working binary is used if the tree is mid-edit) ----
if [ ! -f "$build/CMakeCache.txt" ]; then
    cmake -S "$root" -B "$build" -DCMAKE_BUILD_TYPE=Release >&2
fi
if ! cmake --build "$build" --target comp_cli comp_bench deep_bench raster_bench -j"$(nproc)" >"$build/bench-build.log" 2>&1; then
    if [ -x "$build/bench/comp_bench" ] && [ -x "$build/bin/comp" ]; then
        echo "run.sh: the build failed (see $build/bench-build.log); using the binaries already built" >&2
    else
        tail -30 "$build/bench-build.log" >&2
        exit 1
    fi
fi

# ---- run ----
mkdir -p "$work"
if [ "$quick" -eq 1 ]; then
    results=$work/results-quick.md
    plot=$work/bench-speed-error-quick.png
else
    results=$root/tests/bench/results.md
    plot=$root/docs/bench-speed-error.png
fi
"$build/bench/comp_bench" --work "$work" --comp "$build/bin/comp" --results "$results" \
    --plot-data "$work/plot.tsv" "$@"
# Deep merge and flatten against oiiotool (deep_bench): its own table, after comp_bench's.
if [ -x "$build/bench/deep_bench" ]; then
    deep_size=""
    [ "$quick" -eq 1 ] && deep_size="--width 480 --height 270 --reps 1"
    # shellcheck disable=SC2086
    { echo; echo "## Deep merge and flatten (deep_bench)"; echo;
      "$build/bench/deep_bench" --work "$work/deep" $deep_size; } >>"$results"
fi
# The rasterizer against OpenGL (llvmpipe), appended to the same table file.
if [ "$quick" -eq 0 ] && [ -x "$build/bench/raster_bench" ]; then
    { printf '\n## The rasterizer against llvmpipe (OpenGL through OSMesa)\n\n'
      "$build/bench/raster_bench" --versus-gl --reps 5 --plot-data "$work/raster.tsv"
      printf '\n## Render + composite, drawn whole against band by band (raster_bench --composite)\n\n'
      "$build/bench/raster_bench" --composite --reps 5; } >>"$results"
    if command -v gnuplot >/dev/null 2>&1; then
        gnuplot -e "data='$work/raster.tsv'; out='$root/docs/images/raster-speed-error.png'" \
            "$root/tests/bench/raster_plot.gp" && echo "plot: $root/docs/images/raster-speed-error.png" >&2
    fi
fi

if command -v gnuplot >/dev/null 2>&1; then
    mkdir -p "$(dirname "$plot")"
    gnuplot -e "data='$work/plot.tsv'; out='$plot'" "$root/tests/bench/plot.gp" && echo "plot: $plot" >&2
fi
echo "table: $results" >&2
