#!/usr/bin/env python3
"""The 8-layer 4K over chain from Python (issue 13): comp's Graph through `import comp`
(numpy arrays in, array out) against the same Graph called from C++ (graph_chain_bench, on
the same layers, in the same run), OpenImageIO's Python ImageBufAlgo.over, and numpy written
by hand; each with its max error against a float64 reference. Medians of --reps rounds.

    /usr/bin/python3 tests/bench/python_bench.py --build build [--reps 5] [--threads 2]
                                                 [--size 3840x2160] [--write]

--build is a build folder configured with COMP_BUILD_BENCH=ON (the default) and the Python
module (COMP_PYTHON): it needs build/python and build/bench/graph_chain_bench. OpenImageIO's
row needs python3-openimageio (scripts/deps.sh python3-openimageio); without it that row
says so. The layers are made here: smooth alpha fields that are 0 in places, 1 in others and
fractional between, colour gradients, premultiplied (as comp_bench's chain_layer).

Each output policy is compared with its own: Python writing into an out= array with C++'s
evaluate_into a touched output, Python's new Image with C++'s evaluate (both pay for
allocating and first touching 127 MiB). Both comp sides run in processes of their own that
hold only the layers (read from the same raw files) and the output, so neither pays for the
other's memory or this script's. numpy by hand is also timed into two arrays made once (what
its temporaries' allocation and page faults cost), and comp on one thread, as numpy runs.
Every row gives wall and CPU time (the process's, all threads, user + system): on a shared
machine the wall time of a two-thread run depends on how much of two cores it got.
--write puts the section into tests/bench/results.md between its python_bench.py markers.
"""

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time


def parse_args():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--build", required=True, help="the build folder (build/python, build/bench)")
    p.add_argument("--reps", type=int, default=5)
    p.add_argument("--threads", type=int, default=2)
    p.add_argument("--size", default="3840x2160")
    p.add_argument("--layers", type=int, default=8)
    p.add_argument("--worker", nargs=2, metavar=("MODE", "DIR"), help=argparse.SUPPRESS)  # see PythonWorker
    p.add_argument("--write", action="store_true",
                   help="also put the section in tests/bench/results.md, between its python_bench.py markers")
    return p.parse_args()


ARGS = parse_args()
sys.path.insert(0, os.path.join(os.path.abspath(ARGS.build), "python"))
import numpy  # noqa: E402

import comp  # noqa: E402

try:
    import OpenImageIO as oiio  # noqa: E402
except ImportError:
    oiio = None


def layer(w, h, k):
    rng = numpy.random.default_rng(k)
    fx, fy = (2 + 3 * rng.random()) * 2 * numpy.pi / w, (2 + 3 * rng.random()) * 2 * numpy.pi / h
    px, py = 6.28 * rng.random(), 6.28 * rng.random()
    r0, g0, b0 = rng.random(3)
    x = numpy.arange(w, dtype=numpy.float64)[None, :]
    y = numpy.arange(h, dtype=numpy.float64)[:, None]
    noise = 0.05 * (rng.random((h, w)) - 0.5)
    a = numpy.clip(0.45 + 0.9 * numpy.sin(fx * x + px) * numpy.cos(fy * y + py) + noise, 0, 1)
    u, v = x / w, y / h
    out = numpy.empty((h, w, 4), dtype=numpy.float32)
    out[..., 0] = a * (0.5 * r0 + 0.5 * u)
    out[..., 1] = a * (0.5 * g0 + 0.5 * v)
    out[..., 2] = a * (0.5 * b0 + 0.5 * (1 - u))
    out[..., 3] = a
    return out


def numpy_chain(layers):
    acc = layers[-1]
    for a in reversed(layers[:-1]):
        acc = a + (1 - a[..., 3:]) * acc
    return acc


def comp_graph(layers):
    """One fused Graph over the arrays, wrapped (not copied): the root's node id and the graph."""
    g = comp.Graph()
    root = g.input(comp.Image(layers[-1]))
    for a in reversed(layers[:-1]):
        root = g.over(g.input(comp.Image(a)), root)
    return g, root


def comp_chain(layers, threads, out):
    """Arrays in, the result written into the numpy array `out` (wrapped, not copied)."""
    g, root = comp_graph(layers)
    g.evaluate(root, threads=threads, out=comp.Image(out))
    return out


def comp_chain_new(layers, threads):
    """Arrays in, the result a new comp.Image viewed as an array."""
    g, root = comp_graph(layers)
    return numpy.asarray(g.evaluate(root, threads=threads))


def numpy_chain_preallocated(layers, acc, tmp):
    """numpy by hand again, but into two arrays made once (ufuncs with out=): what is left
    of numpy's time without its temporaries' allocation and first touch."""
    acc[...] = layers[-1]
    for a in reversed(layers[:-1]):
        numpy.subtract(1, a[..., 3:], out=tmp)
        numpy.multiply(tmp, acc, out=acc)
        numpy.add(a, acc, out=acc)
    return acc


def oiio_chain(bufs, threads):
    acc = oiio.ImageBufAlgo.over(bufs[-2], bufs[-1], nthreads=threads)
    for b in reversed(bufs[:-2]):
        acc = oiio.ImageBufAlgo.over(b, acc, nthreads=threads)
    return acc.get_pixels(oiio.FLOAT)


def to_oiio(a):
    h, w, _ = a.shape
    spec = oiio.ImageSpec(w, h, 4, oiio.FLOAT)
    spec.alpha_channel = 3
    buf = oiio.ImageBuf(spec)
    buf.set_pixels(oiio.ROI(0, w, 0, h, 0, 1, 0, 4), a)
    return buf


class ChainProcesses:
    """The layers stored once as raw floats, and the two comp sides run on them, each in a
    process of its own that holds nothing but the layers and its output (as a pipeline's
    would): graph_chain_bench for C++ (MODE into or new) and this script's --worker for
    Python (out or new). Each times `reps` evaluations itself after a warm-up (start and
    reading excluded) and returns its median wall and CPU seconds; result(key) is its output."""

    def __init__(self, layers, w, h):
        self.tmp = tempfile.TemporaryDirectory(prefix="comp-python-bench-")
        self.files = []
        for k, a in enumerate(layers):
            self.files.append(os.path.join(self.tmp.name, f"L{k + 1}.raw"))
            a.tofile(self.files[-1])
        self.w, self.h = w, h

    def cpp(self, mode, threads, reps=5):
        exe = os.path.join(ARGS.build, "bench", "graph_chain_bench")
        out = os.path.join(self.tmp.name, f"cpp-{mode}-{threads}.raw")
        return self._run([exe, str(self.w), str(self.h), str(reps), str(threads), mode, out, *self.files])

    def python(self, mode, threads):
        return self._run([sys.executable, os.path.abspath(__file__), "--build", ARGS.build, "--size", ARGS.size,
                          "--layers", str(len(self.files)), "--threads", str(threads), "--worker", mode, self.tmp.name])

    def _run(self, args):
        r = subprocess.run(args, capture_output=True, text=True, check=True)
        wall, cpu = (float(v) for v in r.stdout.split())
        return wall, cpu

    def result(self, key):
        path = os.path.join(self.tmp.name, key + ".raw")
        return numpy.fromfile(path, dtype=numpy.float32).reshape(self.h, self.w, 4)


def python_worker(mode, folder):
    """--worker: the Python side of ChainProcesses. The layers are read into numpy arrays
    (numpy.fromfile: numpy's own allocation), wrapped, and evaluated 5 times after a warm-up,
    into an out= array made once (`out`) or as a new Image each time (`new`)."""
    w, h = (int(v) for v in ARGS.size.split("x"))
    layers = [numpy.fromfile(os.path.join(folder, f"L{k + 1}.raw"), dtype=numpy.float32).reshape(h, w, 4)
              for k in range(ARGS.layers)]
    out = numpy.empty((h, w, 4), dtype=numpy.float32)
    out[...] = 0  # touched once, as graph_chain_bench's output
    if mode == "out":
        run = lambda: comp_chain(layers, ARGS.threads, out)  # noqa: E731
    else:
        run = lambda: comp_chain_new(layers, ARGS.threads)  # noqa: E731
    run()
    wall, cpu, result = median_of(run, 5)
    result.tofile(os.path.join(folder, f"py-{mode}-{ARGS.threads}.raw"))
    print(f"{wall:.6f} {cpu:.6f}")


def timed(f):
    """Wall and CPU seconds (the whole process: every thread, user and system) of f()."""
    t0, c0 = time.perf_counter(), time.process_time()
    r = f()
    return time.perf_counter() - t0, time.process_time() - c0, r


def median_of(f, n):
    """The median wall and CPU seconds of n calls of f, and the last result. Only one result
    is kept: each replaces the one before once made, as graph_chain_bench's new Image does
    (holding them all would make every call fault in fresh memory)."""
    walls, cpus, result = [], [], None
    for _ in range(n):
        w, c, result = timed(f)
        walls.append(w)
        cpus.append(c)
    return statistics.median(walls), statistics.median(cpus), result


def load_text():
    return " ".join(f"{v:.1f}" for v in os.getloadavg())


def main():
    w, h = (int(v) for v in ARGS.size.split("x"))
    t_start, load_start = time.perf_counter(), load_text()
    layers = [layer(w, h, k + 1) for k in range(ARGS.layers)]
    reference = numpy_chain([a.astype(numpy.float64) for a in layers])
    procs = ChainProcesses(layers, w, h)
    t = ARGS.threads

    acc, tmp = numpy.zeros((h, w, 4), dtype=numpy.float32), numpy.zeros((h, w, 1), dtype=numpy.float32)
    # name: (how it runs, the result's file for a comp process, rounds). A comp row's round is
    # the median of 5 runs in its process; comp rows (a fraction of a second a run) run in
    # twice the rounds of numpy's and OpenImageIO's (seconds).
    comp_rounds = 2 * ARGS.reps
    C_INTO, PY_OUT, C_NEW, PY_NEW, PY_1, NP, NP_PRE, OIIO = (
        f"comp Graph from C++, into a touched output (evaluate_into), {t} threads",
        f"comp Graph from Python, numpy arrays in, out= numpy array, {t} threads",
        f"comp Graph from C++, a new Image each time (evaluate), {t} threads",
        f"comp Graph from Python, numpy arrays in, a new Image out (numpy.asarray), {t} threads",
        "comp Graph from Python, numpy arrays in, out= numpy array, 1 thread",
        "numpy by hand, a + (1 - a[..., 3:]) * b, 1 thread",
        "numpy by hand, into two arrays made once (ufuncs with out=), 1 thread",
        f"OpenImageIO ImageBufAlgo.over from Python, {t} threads",
    )
    runs = {
        C_INTO: (lambda: procs.cpp("into", t), "cpp-into-%d" % t, comp_rounds),
        PY_OUT: (lambda: procs.python("out", t), "py-out-%d" % t, comp_rounds),
        C_NEW: (lambda: procs.cpp("new", t), "cpp-new-%d" % t, comp_rounds),
        PY_NEW: (lambda: procs.python("new", t), "py-new-%d" % t, comp_rounds),
        PY_1: (lambda: procs.python("out", 1), "py-out-1", comp_rounds),
        NP: (lambda: numpy_chain(layers), None, ARGS.reps),
        NP_PRE: (lambda: numpy_chain_preallocated(layers, acc, tmp), None, ARGS.reps),
    }
    if oiio is not None:
        bufs = [to_oiio(a) for a in layers]
        runs[OIIO] = (lambda: oiio_chain(bufs, t), None, ARGS.reps)
    wall, cpu, results = {n: [] for n in runs}, {n: [] for n in runs}, {}
    # Rounds, so that drift on a shared machine hits every row alike.
    for rnd in range(comp_rounds):
        for name, (f, key, rounds) in runs.items():
            if rnd >= rounds:
                continue
            if key:  # a comp process: it writes its result
                ws, cs = f()
                results[name] = key
            else:
                ws, cs, results[name] = timed(f)
            wall[name].append(ws)
            cpu[name].append(cs)
    results = {n: procs.result(r) if isinstance(r, str) else r for n, r in results.items()}
    med = {n: (statistics.median(wall[n]), statistics.median(cpu[n])) for n in runs}

    def err(a):
        return float(numpy.max(numpy.abs(a.astype(numpy.float64) - reference)))

    def same(a, b):
        return numpy.array_equal(results[a].view(numpy.uint32), results[b].view(numpy.uint32))

    identical, identical_new = same(PY_OUT, C_INTO), same(PY_NEW, C_NEW)
    base_w, base_c = med[C_INTO]
    lines = [
        f"{ARGS.layers}-layer over chain, {w}×{h} float RGBA ({w * h * 16 / 2**20:.0f} MiB a layer); medians of "
        f"{comp_rounds} rounds for comp (a round's figure the median of 5 runs in a process holding only the layers and "
        f"its output, C++ and Python alike), {ARGS.reps} for numpy and OpenImageIO; whole run {time.perf_counter() - t_start:.0f} s; load average {load_start} at the start, "
        f"{load_text()} at the end (1, 5, 15 min). CPU is the process's CPU time over all its threads, user and "
        "system (page faults included): on a loaded machine the steadier figure. Python's results are bit-identical "
        f"to C++'s: out= {identical}, new Image {identical_new}.",
        "",
        "| run | wall ms | CPU ms | wall vs C++ into | CPU vs C++ into | max error vs float64 |",
        "|---|---:|---:|---:|---:|---:|",
    ]
    for name in runs:
        ws, cs = med[name]
        lines.append(f"| {name} | {ws * 1e3:.1f} | {cs * 1e3:.1f} | {ws / base_w:.2f}× | {cs / base_c:.2f}× "
                     f"| {err(results[name]):.2g} |")
    if oiio is None:
        lines.append("| OpenImageIO ImageBufAlgo.over: not run (python3-openimageio is not installed) | | | | | |")

    def ratio(a, b):
        return f"{med[a][0] / med[b][0]:.2f}× wall, {med[a][1] / med[b][1]:.2f}× CPU"

    lines += [
        "",
        f"- Python (arrays in, out= array) against the C++ Graph into its output: {ratio(PY_OUT, C_INTO)} (target ≤ 1.10×).",
        f"- Python (arrays in, new Image out) against the C++ Graph making a new Image: {ratio(PY_NEW, C_NEW)}.",
        f"- numpy by hand against Python (out= array): {ratio(NP, PY_OUT)} slower (target ≥ 10×); "
        f"without numpy's temporaries: {ratio(NP_PRE, PY_OUT)}; against comp on 1 thread as numpy is: "
        f"{ratio(NP, PY_1)}; comp's 1 → {t} threads: {ratio(PY_1, PY_OUT)}.",
    ]
    if oiio is not None:
        lines.append(f"- OpenImageIO against Python (out= array): {ratio(OIIO, PY_OUT)} slower.")
    section = "\n".join([START, "## From Python: the 8-layer chain through `import comp` (python_bench.py)", "", *lines, END]) + "\n"
    print(section)
    if ARGS.write:
        write_section(os.path.join(os.path.dirname(os.path.abspath(__file__)), "results.md"), section)


START, END = "<!-- python_bench.py -->", "<!-- /python_bench.py -->"


def write_section(path, section):
    """Replaces the section between the markers in path, or appends it (as frames.sh does)."""
    with open(path) as f:
        text = f.read()
    start, end = text.find(START), text.find(END)
    if start >= 0 and end > start:
        text = text[:start] + section + text[end + len(END) + 1 :]
    else:
        text = text.rstrip("\n") + "\n\n" + section
    with open(path, "w") as f:
        f.write(text)


if __name__ == "__main__":
    if ARGS.worker:
        python_worker(*ARGS.worker)
    else:
        main()
