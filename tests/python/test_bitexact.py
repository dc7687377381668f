"""Results through Python equal the C++ API's bit for bit, on the hard-case inputs.

The C++ side is the comp command (the same libcomp, no Python) run on the same inputs
stored as float EXR, which keeps every bit; its outputs are float EXR too. Covered: every
operator (binary ones with A's data window inside B's and overlapping it, so the extent
rule's every part is exercised), a Graph, and a script.
"""

import os
import unittest

import numpy

import comp
from support import TempDirTest, hard_case

FRAME = (0, 0, 40, 30)


def at_offset(array, offset):
    """A copy of array whose first pixel lies `offset` bytes past a 64-byte boundary."""
    raw = numpy.empty(array.nbytes + 128, dtype=numpy.uint8)
    start = (-raw.ctypes.data) % 64 + offset
    copy = raw[start : start + array.nbytes].view(numpy.float32).reshape(array.shape)
    copy[...] = array
    return copy


class BitIdentical(TempDirTest):
    def setUp(self):
        super().setUp()
        # A inside the frame at an offset, B over the whole frame, C overlapping A partly.
        self.A = comp.Image(hard_case(18, 24, seed=11), display=FRAME, origin=(3, 5))
        self.B = comp.Image(hard_case(30, 40, seed=12), display=FRAME)
        self.C = comp.Image(hard_case(20, 20, seed=13), display=FRAME, origin=(18, 2))
        self.files = {}
        for name, img in (("A", self.A), ("B", self.B), ("C", self.C)):
            self.files[name] = self.path(name + ".exr")
            comp.write(img, self.files[name], data_type="float", compression="none")
        # The images as the comp command sees them (also checks that float EXR keeps every bit).
        self.read = {n: comp.read(f) for n, f in self.files.items()}
        for n, img in (("A", self.A), ("B", self.B), ("C", self.C)):
            self.assertBitIdentical(self.read[n], img, "float EXR round trip of " + n)

    def cpp(self, script, name):
        """The comp command's result of script over A, B, C (the names it uses)."""
        out = self.path(name + ".exr")
        bindings = [f"{n}={f}" for n, f in self.files.items() if n in script]
        self.run_comp("-e", script, *bindings, "--data-type", "float", "-o", out)
        return comp.read(out)

    def test_every_operator(self):
        for row in comp.operators():
            name = row["name"]
            with self.subTest(name):
                if row["kind"] == "binary":
                    script_name = "in" if name == "in_" else name
                    got = getattr(comp, name)(self.A, self.B)
                    want = self.cpp(f"{script_name}(A, B)", name)
                    self.assertBitIdentical(got, want, f"{name}(A, B)")
                    got = getattr(comp, name)(self.C, self.A)
                    want = self.cpp(f"{script_name}(C, A)", name + "-CA")
                    self.assertBitIdentical(got, want, f"{name}(C, A)")
                else:
                    got = getattr(comp, name)(self.A, 0.3)
                    want = self.cpp(f"{name}(A, 0.3)", name)
                    self.assertBitIdentical(got, want, f"{name}(A, 0.3)")

    def test_a_graph(self):
        g = comp.Graph()
        a, b, c = g.input(self.A, "A"), g.input(self.B, "B"), g.input(self.C, "C")
        root = g.xor(g.over(g.in_(a, c), g.darken(b, 0.8)), g.dissolve(g.plus(c, a), 0.6))
        got = g.evaluate(root)
        want = self.cpp("((A in C) over darken(B, 0.8)) xor dissolve(C plus A, 0.6)", "graph")
        self.assertBitIdentical(got, want, "the graph")
        self.assertBitIdentical(g.evaluate(root, threads=1, span_pixels=7), got, "1 thread, 7-pixel spans")

    def test_a_script(self):
        text = "T = (A atop B) out C\nU = opaque(T, 0.7) under B\nU plus darken(C, 2)"
        script = comp.compile(text)
        self.assertEqual(script.inputs, ["A", "B", "C"])
        got = script.evaluate(A=self.A, B=self.files["B"], C=self.C)
        script_file = self.path("s.comp")
        with open(script_file, "w") as f:
            f.write(text)
        out = self.path("script.exr")
        self.run_comp(script_file, *[f"{n}={f}" for n, f in self.files.items()], "--data-type", "float", "-o", out)
        self.assertBitIdentical(got, comp.read(out), "the script")

    def test_arrays_at_every_offset_within_a_cache_line(self):
        """numpy's arrays start 16 bytes into a cache line, comp's images at one; comp lines
        its working buffers up with the inputs (docs/python.md). The bits stay the C++ ones
        at every offset, for the inputs and for an out= array."""
        text = "((A in C) over darken(B, 0.8)) xor dissolve(C plus A, 0.6)"
        want = self.cpp(text, "offsets")
        for offset in (0, 16, 32, 48):
            with self.subTest(offset=offset):
                images = {n: comp.Image(at_offset(numpy.asarray(self.read[n]), offset), display=FRAME,
                                        origin=(self.read[n].data.x0, self.read[n].data.y0)) for n in "ABC"}
                for n, img in images.items():
                    self.assertEqual(numpy.asarray(img).ctypes.data % 64, offset, n)
                g = comp.Graph()
                a, b, c = (g.input(images[n], n) for n in "ABC")
                root = g.xor(g.over(g.in_(a, c), g.darken(b, 0.8)), g.dissolve(g.plus(c, a), 0.6))
                self.assertBitIdentical(g.evaluate(root), want, "new Image")
                extent = g.extent(root)
                out = comp.Image(at_offset(numpy.zeros((extent.height, extent.width, 4), numpy.float32), 48 - offset),
                                 display=FRAME, origin=(extent.x0, extent.y0))
                self.assertBitIdentical(g.evaluate(root, out=out), want, "out=")

    def test_eager_equals_fused(self):
        g = comp.Graph()
        self.assertBitIdentical(g.evaluate(g.over(g.input(self.A), g.input(self.B))), comp.over(self.A, self.B), "over")


if __name__ == "__main__":
    unittest.main()
