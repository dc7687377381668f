#!/bin/sh
# Two builds of comp side by side: the in-memory workloads of comp_bench and the
# rasterizer's raster_bench, alternating the builds REPS times, medians per row, with each
# row's error beside it (the errors must agree: a change that alters results shows there).
#
#     tests/bench/compare.sh BASE_BUILD NEW_BUILD [REPS]      # e.g. ../old/build build
#
# Run from the repository root (raster_bench finds examples/scenes from there). A refactor
# that must not slow anything down is checked with it against the build before the change.
set -eu
base=$1 new=$2 reps=${3:-3}
work=${TMPDIR:-/tmp}/comp-bench-compare
mkdir -p "$work"
i=1
while [ "$i" -le "$reps" ]; do
    "$base/bench/comp_bench" --only mem --work "$work/base" >"$work/mem-base-$i.md" 2>/dev/null
    "$new/bench/comp_bench" --only mem --work "$work/new" >"$work/mem-new-$i.md" 2>/dev/null
    "$base/bench/raster_bench" --threads 2 >"$work/raster-base-$i.txt" 2>&1
    "$new/bench/raster_bench" --threads 2 >"$work/raster-new-$i.txt" 2>&1
    i=$((i + 1))
done
/usr/bin/python3 - "$work" <<'PY'
import glob, re, statistics, sys
work = sys.argv[1]
def mem(f):
    rows = {}
    for line in open(f):
        c = [x.strip() for x in line.strip().strip('|').split('|')]
        if not line.startswith('| ') or c[0] == 'workload' or len(c) < 8: continue
        try: ms = float(c[2])
        except ValueError: continue
        rows[(c[0], re.sub(r'\s*\([^)]*\)', '', c[1]))] = (ms, c[7])  # measured notes vary by run
    return rows
def raster(f):
    rows = {}
    for line in open(f):
        c = line.split()
        if len(c) >= 8 and c[0] != 'scene': rows[(c[0], c[1], c[2], c[3])] = (float(c[4]), c[6])
    return rows
def table(load, pattern, title):
    b = [load(f) for f in sorted(glob.glob(f'{work}/{pattern}-base-*'))]
    n = [load(f) for f in sorted(glob.glob(f'{work}/{pattern}-new-*'))]
    print(f'\n{title}\n\n| row | base ms | new ms | new/base | error base | error new |\n|---|---:|---:|---:|---:|---:|')
    for k in b[0]:
        bs = [x[k][0] for x in b if k in x]; ns = [x[k][0] for x in n if k in x]
        if not ns: continue
        bm, nm = statistics.median(bs), statistics.median(ns)
        print(f'| {" / ".join(k)} | {bm:.1f} | {nm:.1f} | {nm / bm:.2f} | {b[0][k][1]} | {n[0][k][1]} |')
table(mem, 'mem', 'In memory (comp_bench --only mem), medians')
table(raster, 'raster', 'Rasterizer (raster_bench --threads 2), medians')
PY
