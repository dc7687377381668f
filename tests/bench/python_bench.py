#!/usr/bin/env python3
"""The 8-layer 4K over chain from Python (issue 13): comp's Graph through `import comp`
(numpy arrays in, array out) against the same Graph called from C++ (graph_chain_bench, on
the same layers, in the same run), OpenImageIO's Python ImageBufAlgo.over, and numpy written
by hand; each with its max error against a float64 reference. Medians of --reps rounds.

    /usr/bin/python3 tests/bench/python_bench.py --build build [--reps 5] [--threads 2]
                                                 [--size 3840x2160] [--results FILE]

--build is a build folder configured with COMP_BUILD_BENCH=ON (the default) and the Python
module (COMP_PYTHON): it needs build/python and build/bench/graph_chain_bench. OpenImageIO's
row needs python3-openimageio (scripts/deps.sh python3-openimageio); without it that row
says so. The layers are made here: smooth alpha fields that are 0 in places, 1 in others and
fractional between, colour gradients, premultiplied (as comp_bench's chain_layer).

Each output policy is compared with its own: Python writing into an out= array with C++'s
evaluate_into a touched output, Python's new Image with C++'s evaluate (both pay for
allocating and first touching 127 MiB). numpy by hand is also timed into two arrays made
once, which shows how much of its time is its temporaries' allocation and page faults.
Every row gives wall and CPU time (the process's, all threads, user + system): on a shared
machine the wall time of a two-thread run depends on how much of two cores it got.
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
    p.add_argument("--results", default=None, help="also write the table to this Markdown file")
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


class CppChain:
    """graph_chain_bench on the same layers, stored once as raw floats: each call runs it in
    `mode` (into: a touched output; new: a new Image each time), timing `reps` evaluations
    itself (process start and reading excluded), and returns its median wall and CPU
    seconds; .result is its output."""

    def __init__(self, layers, w, h, threads):
        self.tmp = tempfile.TemporaryDirectory(prefix="comp-python-bench-")
        self.files = []
        for k, a in enumerate(layers):
            self.files.append(os.path.join(self.tmp.name, f"L{k + 1}.raw"))
            a.tofile(self.files[-1])
        self.out = os.path.join(self.tmp.name, "out.raw")
        self.exe = os.path.join(ARGS.build, "bench", "graph_chain_bench")
        self.w, self.h, self.threads = w, h, threads

    def __call__(self, mode, reps=5):
        args = [self.exe, str(self.w), str(self.h), str(reps), str(self.threads), mode, self.out, *self.files]
        r = subprocess.run(args, capture_output=True, text=True, check=True)
        wall, cpu = (float(v) for v in r.stdout.split())
        return wall, cpu

    @property
    def result(self):
        return numpy.fromfile(self.out, dtype=numpy.float32).reshape(self.h, self.w, 4)


def timed(f):
    """Wall and CPU seconds (the whole process: every thread, user and system) of f()."""
    t0, c0 = time.perf_counter(), time.process_time()
    r = f()
    return time.perf_counter() - t0, time.process_time() - c0, r


def median_of(f, n):
    """The median wall and CPU seconds of n calls of f, and the last result."""
    runs = [timed(f) for _ in range(n)]
    return statistics.median(r[0] for r in runs), statistics.median(r[1] for r in runs), runs[-1][2]


def load_text():
    return " ".join(f"{v:.1f}" for v in os.getloadavg())


def main():
    w, h = (int(v) for v in ARGS.size.split("x"))
    t_start, load_start = time.perf_counter(), load_text()
    layers = [layer(w, h, k + 1) for k in range(ARGS.layers)]
    reference = numpy_chain([a.astype(numpy.float64) for a in layers])
    cpp = CppChain(layers, w, h, ARGS.threads)
    t = ARGS.threads

    out = numpy.zeros((h, w, 4), dtype=numpy.float32)  # touched once, as graph_chain_bench's output
    acc, tmp = numpy.zeros_like(out), numpy.zeros((h, w, 1), dtype=numpy.float32)
    # (name, how it runs, calls a round, rounds). comp rows (a fraction of a second each) run
    # 5 times back to back a round and count their median, as graph_chain_bench does inside
    # its process, in twice the rounds of numpy's (seconds) and OpenImageIO's (minutes).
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
        C_INTO: (lambda: cpp("into"), 1, comp_rounds),
        PY_OUT: (lambda: comp_chain(layers, t, out), 5, comp_rounds),
        C_NEW: (lambda: cpp("new"), 1, comp_rounds),
        PY_NEW: (lambda: comp_chain_new(layers, t), 5, comp_rounds),
        PY_1: (lambda: comp_chain(layers, 1, out), 5, comp_rounds),
        NP: (lambda: numpy_chain(layers), 1, ARGS.reps),
        NP_PRE: (lambda: numpy_chain_preallocated(layers, acc, tmp), 1, ARGS.reps),
    }
    if oiio is not None:
        bufs = [to_oiio(a) for a in layers]
        runs[OIIO] = (lambda: oiio_chain(bufs, t), 1, min(3, ARGS.reps))  # minutes a run under load
    comp_chain(layers, t, out), comp_chain_new(layers, t)  # the module's code and threads warmed up
    wall, cpu, results = {n: [] for n in runs}, {n: [] for n in runs}, {}
    # Rounds, so that drift on a shared machine hits every row alike.
    for rnd in range(comp_rounds):
        for name, (f, calls, rounds) in runs.items():
            if rnd >= rounds:
                continue
            if name in (C_INTO, C_NEW):
                (ws, cs), results[name] = f(), None
            else:
                ws, cs, results[name] = median_of(f, calls)
            wall[name].append(ws)
            cpu[name].append(cs)
    # Both C++ modes run the same program; the file holds the last run's result.
    results[C_INTO] = results[C_NEW] = cpp.result
    med = {n: (statistics.median(wall[n]), statistics.median(cpu[n])) for n in runs}

    def err(a):
        return float(numpy.max(numpy.abs(a.astype(numpy.float64) - reference)))

    identical = numpy.array_equal(results[PY_OUT].view(numpy.uint32), results[C_INTO].view(numpy.uint32))
    identical_new = numpy.array_equal(results[PY_NEW].view(numpy.uint32), results[C_INTO].view(numpy.uint32))
    base_w, base_c = med[C_INTO]
    lines = [
        f"{ARGS.layers}-layer over chain, {w}×{h} float RGBA ({w * h * 16 / 2**20:.0f} MiB a layer); medians of "
        f"{comp_rounds} rounds for comp (a round's figure the median of 5 runs), {ARGS.reps} for numpy, "
        f"{min(3, ARGS.reps)} for OpenImageIO; whole run {time.perf_counter() - t_start:.0f} s; load average {load_start} at the start, "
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
    table = "\n".join(lines) + "\n"
    print(table)
    if ARGS.results:
        with open(ARGS.results, "w") as f:
            f.write(table)


if __name__ == "__main__":
    main()
