#!/usr/bin/env python3
"""The 8-layer 4K over chain from Python (issue 13): comp's Graph through `import comp`
(numpy arrays in, array out) against the same Graph called from C++ (graph_chain_bench, on
the same layers, in the same run), OpenImageIO's Python ImageBufAlgo.over, and numpy written
by hand; each with its max error against a float64 reference. Medians of --reps runs.

    /usr/bin/python3 tests/bench/python_bench.py --build build [--reps 5] [--threads 2]
                                                 [--size 3840x2160] [--results FILE]

--build is a build folder configured with COMP_BUILD_BENCH=ON (the default) and the Python
module (COMP_PYTHON): it needs build/python and build/bench/graph_chain_bench. OpenImageIO's
row needs python3-openimageio (scripts/deps.sh python3-openimageio); without it that row
says so. The layers are made here: smooth alpha fields that are 0 in places, 1 in others and
fractional between, colour gradients, premultiplied (as comp_bench's chain_layer).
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


def comp_chain(layers, threads, out):
    """Arrays in (wrapped, not copied), one fused Graph, the result written into `out`."""
    g = comp.Graph()
    root = g.input(comp.Image(layers[-1]))
    for a in reversed(layers[:-1]):
        root = g.over(g.input(comp.Image(a)), root)
    g.evaluate(root, threads=threads, out=comp.Image(out))
    return out


def comp_images(layers):
    """The layers in images comp allocated (64-byte aligned, huge pages), filled through
    numpy views of them: what a pipeline that makes its layers in numpy can do instead of
    wrapping numpy's own arrays (16-byte aligned, which costs vector loads across lines)."""
    images = []
    for a in layers:
        img = comp.Image(a.shape[1], a.shape[0])
        numpy.asarray(img)[...] = a
        images.append(img)
    return images


def comp_chain_images(images, threads, out):
    g = comp.Graph()
    root = g.input(images[-1])
    for img in reversed(images[:-1]):
        root = g.over(g.input(img), root)
    g.evaluate(root, threads=threads, out=out)
    return numpy.asarray(out)


def comp_chain_new(layers, threads):
    """The same, the result a new comp.Image viewed as an array."""
    g = comp.Graph()
    root = g.input(comp.Image(layers[-1]))
    for a in reversed(layers[:-1]):
        root = g.over(g.input(comp.Image(a)), root)
    return numpy.asarray(g.evaluate(root, threads=threads))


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
    """graph_chain_bench on the same layers, stored once as raw floats: each call runs it
    (it times `reps` evaluations itself, process start and reading excluded) and returns
    its median seconds; .result is its output."""

    def __init__(self, layers, w, h, threads):
        self.tmp = tempfile.TemporaryDirectory(prefix="comp-python-bench-")
        self.files = []
        for k, a in enumerate(layers):
            self.files.append(os.path.join(self.tmp.name, f"L{k + 1}.raw"))
            a.tofile(self.files[-1])
        self.out = os.path.join(self.tmp.name, "out.raw")
        self.exe = os.path.join(ARGS.build, "bench", "graph_chain_bench")
        self.w, self.h, self.threads = w, h, threads

    def __call__(self, reps=3):
        args = [self.exe, str(self.w), str(self.h), str(reps), str(self.threads), self.out, *self.files]
        r = subprocess.run(args, capture_output=True, text=True, check=True)
        return float(r.stdout.strip())

    @property
    def result(self):
        return numpy.fromfile(self.out, dtype=numpy.float32).reshape(self.h, self.w, 4)


def main():
    w, h = (int(v) for v in ARGS.size.split("x"))
    t_start = time.perf_counter()
    layers = [layer(w, h, k + 1) for k in range(ARGS.layers)]
    reference = numpy_chain([a.astype(numpy.float64) for a in layers])
    cpp = CppChain(layers, w, h, ARGS.threads)

    out = numpy.empty((h, w, 4), dtype=numpy.float32)
    images, out_image = comp_images(layers), comp.Image(w, h)
    runs = {
        "comp Graph from Python, comp-allocated arrays (numpy views) in and out": lambda: comp_chain_images(images, ARGS.threads, out_image),
        "comp Graph from Python, arrays in, out= array": lambda: comp_chain(layers, ARGS.threads, out),
        "comp Graph from Python, arrays in, new Image out": lambda: comp_chain_new(layers, ARGS.threads),
        "numpy by hand, a + (1 - a[..., 3:]) * b": lambda: numpy_chain(layers),
    }
    if oiio is not None:
        bufs = [to_oiio(a) for a in layers]
        runs[f"OpenImageIO ImageBufAlgo.over from Python, {ARGS.threads} threads"] = lambda: oiio_chain(bufs, ARGS.threads)
    for f in list(runs.values())[:3]:
        f()  # first touch of the output and of the module's code, as graph_chain_bench warms up
    times = {name: [] for name in runs}
    cpp_times = []
    results = {}

    def timed(f):
        t0 = time.perf_counter()
        r = f()
        return time.perf_counter() - t0, r

    # Rounds, C++ included, so drift on a shared machine hits every row alike. In each round
    # every comp row runs 3 times back to back and count their median (graph_chain_bench
    # does so inside its process); numpy runs once and OpenImageIO (minutes) in 3 rounds.
    for rnd in range(ARGS.reps):
        cpp_times.append(cpp(3))
        for k, (name, f) in enumerate(runs.items()):
            if k < 3:
                ts = []
                for _ in range(3):
                    t, results[name] = timed(f)
                    ts.append(t)
                times[name].append(statistics.median(ts))
            elif k == 3 or rnd < 3:
                t, results[name] = timed(f)
                times[name].append(t)
    cpp_s, cpp_out = statistics.median(cpp_times), cpp.result

    def err(a):
        return float(numpy.max(numpy.abs(a.astype(numpy.float64) - reference)))

    rows = [(f"comp Graph from C++ (graph_chain_bench), {ARGS.threads} threads", cpp_s, err(cpp_out))]
    rows += [(name, statistics.median(t), err(results[name])) for name, t in times.items()]
    if oiio is None:
        rows.append(("OpenImageIO ImageBufAlgo.over: not run (python3-openimageio is not installed)", None, None))
    identical = numpy.array_equal(results[next(iter(runs))].view(numpy.uint32), cpp_out.view(numpy.uint32))
    lines = [
        f"{ARGS.layers}-layer over chain, {w}×{h} float RGBA, {ARGS.threads} threads, medians of {ARGS.reps} rounds "
        f"(OpenImageIO: {min(3, ARGS.reps)}); "
        f"whole run {time.perf_counter() - t_start:.0f} s. Python's comp result is bit-identical to C++'s: {identical}.",
        "",
        "| run | median | vs comp from C++ | max error vs float64 |",
        "|---|---:|---:|---:|",
    ]
    for name, s, e in rows:
        if s is None:
            lines.append(f"| {name} | | | |")
        else:
            lines.append(f"| {name} | {s * 1e3:.1f} ms | {s / cpp_s:.2f}× | {e:.2g} |")
    table = "\n".join(lines) + "\n"
    print(table)
    if ARGS.results:
        with open(ARGS.results, "w") as f:
            f.write(table)


if __name__ == "__main__":
    main()
