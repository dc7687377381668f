#!/usr/bin/env bash
# Sequences (docs/farm.md): a 96-frame 1920x1080 PNG composite, `L over P` with L rendered
# and P a PNG plate sequence, one frame after another against frames in parallel, with the
# peak memory of each; and what a Slurm job array adds per task.
#
#     tests/bench/frames.sh [--reps N] [--frames N] [--no-slurm] [--write]
#
# Uses build/bin/comp (or $COMP_EXE); works in $COMP_BENCH_WORK (default $TMPDIR/comp-frames).
# Prints a Markdown section; --write also puts it in tests/bench/results.md between its
# markers. Medians of --reps runs (default 3), each mode run in turn, with the spread
# (smallest to largest) beside; ratios are of the medians, measured in the same run.
set -euo pipefail
root=$(cd "$(dirname "$0")/../.." && pwd)
comp=${COMP_EXE:-$root/build/bin/comp}
work=${COMP_BENCH_WORK:-${TMPDIR:-/tmp}/comp-frames}
reps=3 frames=96 slurm=1 write=0
while [ $# -gt 0 ]; do
    case "$1" in
        --reps) reps=$2; shift 2 ;;
        --frames) frames=$2; shift 2 ;;
        --no-slurm) slurm=0; shift ;;
        --write) write=1; shift ;;
        *) echo "frames.sh: unknown option $1" >&2; exit 2 ;;
    esac
done
[ -x "$comp" ] || { echo "frames.sh: no comp at $comp (build comp_cli, or set COMP_EXE)" >&2; exit 1; }
mkdir -p "$work"
cd "$work"
load_start=$(cut -d' ' -f1-3 /proc/loadavg)

# A 1920x1080 version of example 06's scene: the plate is a dissolving render, L a sphere.
sed -e 's/"width": 384/"width": 1920/' -e 's/"height": 256/"height": 1080/' \
    "$root/examples/06-transition/transition.json" >shot.json
if [ ! -f "plate.$(printf %04d "$frames").png" ]; then
    "$comp" -e 'dissolve(render("shot.json", objects=["BackdropD", "Cone"]), frame / 96)' \
        --frames "1-$frames" --threads 2 -o plate.####.png
fi
script='L = render("shot.json", objects=["Sphere"]); L over P'

# "seconds peak_MiB" of one run of comp with these arguments.
measure() {
    rm -f out.*.png
    /usr/bin/time -f "%e %M" -o time.txt "$comp" -e "$script" P=plate.####.png --frames "1-$frames" \
        --threads 2 "$@" -o out.####.png
    awk '{ printf "%s %.0f\n", $1, $2 / 1024 }' time.txt
}
median() { sort -n | awk '{ v[NR] = $1 } END { print v[int((NR + 1) / 2)] }'; }
spread() { sort -n | awk 'NR == 1 { lo = $1 } { hi = $1 } END { printf "%s–%s", lo, hi }'; }

: >seq.txt
: >par.txt
for _ in $(seq "$reps"); do
    measure --parallel-frames 1 >>seq.txt
    measure >>par.txt
done
"$comp" -e "$script" P=plate.####.png --frames 1-3 --threads 2 -v -o probe.####.png 2>&1 | grep '^frames:' >probe.txt || true
seq_s=$(cut -d' ' -f1 seq.txt | median); par_s=$(cut -d' ' -f1 par.txt | median)
seq_m=$(cut -d' ' -f2 seq.txt | median); par_m=$(cut -d' ' -f2 par.txt | median)

section=$(mktemp)
{
    echo "<!-- frames.sh -->"
    echo "## Sequences: frames in parallel, and a Slurm array (tests/bench/frames.sh)"
    echo
    echo "$frames frames of 1920×1080, \`L over P\`: L rendered (example 06's sphere), P a PNG plate"
    echo "sequence, PNG out; 2 threads (\`--threads 2\`) on $(nproc) cores; medians of $reps runs, the spread"
    echo "beside. Load average at the start: $load_start; after the timed runs: $(cut -d' ' -f1-3 /proc/loadavg)"
    echo "(a shared machine: read the ratio, not the seconds)."
    echo
    echo "| run | median s | spread s | frames/s | ratio | peak RSS MiB (median) |"
    echo "|---|---:|---:|---:|---:|---:|"
    echo "| one frame after another (\`--parallel-frames 1\`, 2 threads a frame) | $seq_s | $(cut -d' ' -f1 seq.txt | spread) | $(awk -v n="$frames" -v s="$seq_s" 'BEGIN { printf "%.2f", n / s }') | 1.00× | $seq_m |"
    echo "| frames in parallel (chosen: $(sed 's/^frames: //' probe.txt)) | $par_s | $(cut -d' ' -f1 par.txt | spread) | $(awk -v n="$frames" -v s="$par_s" 'BEGIN { printf "%.2f", n / s }') | $(awk -v a="$seq_s" -v b="$par_s" 'BEGIN { printf "%.2f", a / b }')× faster | $par_m |"
} >"$section"

if [ "$slurm" -eq 1 ]; then
    cluster=$work/cluster
    if "$root/tests/slurm/cluster.sh" start "$cluster" $$ 2>slurm.err; then
        trap '"$root/tests/slurm/cluster.sh" stop "$cluster"' EXIT
        export SLURM_CONF=$cluster/slurm.conf
        tasks=8 small=8
        # The same 8 one-frame tasks run directly, 2 at a time, and as a Slurm array of 8
        # tasks of 1 CPU on this 2-CPU node: the difference per task is Slurm's overhead.
        args=(-e "$script" P=plate.####.png --frames "1-$small")
        : >direct.txt
        : >array.txt
        for _ in $(seq "$reps"); do
            rm -f task.*.png
            s=$(date +%s.%N)
            seq "$tasks" | xargs -P 2 -I{} "$comp" "${args[@]}" --threads 1 --task "{}/$tasks" -o task.####.png
            awk -v a="$(date +%s.%N)" -v b="$s" 'BEGIN { printf "%.3f\n", a - b }' >>direct.txt
            rm -f task.*.png
            s=$(date +%s.%N)
            job=$("$root/scripts/comp-farm" --tasks "$tasks" --cpus 1 --logs logs --comp "$comp" -- "${args[@]}" -o task.####.png)
            while [ -n "$(squeue -h -j "$job" -o %i 2>/dev/null)" ]; do sleep 0.05; done
            [ "$(ls task.*.png | wc -l)" -eq "$small" ] || { echo "frames.sh: the array did not write every frame (logs/)" >&2; exit 1; }
            awk -v a="$(date +%s.%N)" -v b="$s" 'BEGIN { printf "%.3f\n", a - b }' >>array.txt
        done
        d=$(median <direct.txt); a=$(median <array.txt)
        {
            echo
            echo "Slurm array overhead: $tasks tasks of one frame each (1 CPU a task, 2 at a time), run directly"
            echo "with \`xargs -P 2\` against \`scripts/comp-farm --tasks $tasks\` on a single-node cluster"
            echo "(tests/slurm/cluster.sh, \`batch_sched_delay=0,sched_min_interval=0\`), from submit to the last task done:"
            echo
            echo "| run | median s | spread s | per task s |"
            echo "|---|---:|---:|---:|"
            awk -v d="$d" -v a="$a" -v n="$tasks" -v sd="$(spread <direct.txt)" -v sa="$(spread <array.txt)" 'BEGIN {
                printf "| directly | %.2f | %s | %.2f |\n", d, sd, d / n
                printf "| Slurm array | %.2f | %s | %.2f |\n", a, sa, a / n
                printf "| overhead of the array | %.2f | | **%.2f** per task |\n", a - d, (a - d) / n }'
        } >>"$section"
    else
        printf '\nSlurm array overhead: not measured (%s).\n' "$(tail -1 slurm.err)" >>"$section"
    fi
fi
echo "<!-- /frames.sh -->" >>"$section"
cat "$section"
if [ "$write" -eq 1 ]; then
    results=$root/tests/bench/results.md
    python3 - "$results" "$section" <<'PY'
import sys
path, section = sys.argv[1], open(sys.argv[2]).read()
text = open(path).read()
start, end = text.find("<!-- frames.sh -->"), text.find("<!-- /frames.sh -->")
if start >= 0 and end > start:
    text = text[:start] + section + text[end + len("<!-- /frames.sh -->\n"):]
else:
    text = text.rstrip("\n") + "\n\n" + section
open(path, "w").write(text)
PY
fi
