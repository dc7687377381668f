"""What the Python tests share: hard-case images, bit-exact comparison, the comp command.

CTest runs each test_*.py with PYTHONPATH at build/python and COMP_EXE set to the comp
command (tests/python/CMakeLists.txt).
"""

import os
import shutil
import subprocess
import tempfile
import unittest

import numpy

import comp

COMP_EXE = os.environ.get("COMP_EXE", "")

# The hard cases of comp's numerical policy: alpha 0 (empty and emissive, colour at alpha 0),
# denormal colours and alphas, HDR colour far above 1, alpha above 1 (after plus), ordinary
# fractions, and exactly 1.
HARD_VALUES = numpy.array([0.0, 1.0, 0.5, 0.25, 0.75, 1e-40, 3e-39, 1e-45, 50.0, 1e4, 1.5, 2.0], dtype=numpy.float32)


def hard_case(height, width, seed):
    """An (H, W, 4) float32 array whose pixels mix the hard values in every channel."""
    rng = numpy.random.default_rng(seed)
    pixels = rng.choice(HARD_VALUES, size=(height, width, 4)).astype(numpy.float32)
    # Every fourth pixel emissive (alpha 0, colour kept) and every seventh fully empty.
    flat = pixels.reshape(-1, 4)
    flat[::4, 3] = 0
    flat[::7, :] = 0
    return pixels


def full_frame(image):
    """image over its whole display window as an (H, W, 4) array, zero outside its data window."""
    d, f = image.data, image.display
    out = numpy.zeros((f.height, f.width, 4), dtype=numpy.float32)
    if not d.empty:
        out[d.y0 - f.y0 : d.y1 - f.y0, d.x0 - f.x0 : d.x1 - f.x0] = numpy.asarray(image)
    return out


class TempDirTest(unittest.TestCase):
    """A test case with a fresh folder self.tmp, removed afterwards."""

    def setUp(self):
        self.tmp = tempfile.mkdtemp(prefix="comp-python-test-")

    def tearDown(self):
        shutil.rmtree(self.tmp, ignore_errors=True)

    def path(self, name):
        return os.path.join(self.tmp, name)

    def assertBitIdentical(self, got, want, what):
        g, w = full_frame(got), full_frame(want)
        self.assertEqual(g.shape, w.shape, what)
        same = g.view(numpy.uint32) == w.view(numpy.uint32)
        if not same.all():
            y, x, c = numpy.argwhere(~same)[0]
            self.fail(f"{what}: {(~same).sum()} values differ, first at ({x}, {y}) channel {c}: {g[y, x, c]!r} vs {w[y, x, c]!r}")

    def run_comp(self, *args):
        """Runs the comp command; fails the test with its output unless it exits 0."""
        if not COMP_EXE:
            self.skipTest("COMP_EXE is not set (run through ctest)")
        r = subprocess.run([COMP_EXE, *args], capture_output=True, text=True)
        self.assertEqual(r.returncode, 0, f"comp {' '.join(args)}\n{r.stdout}{r.stderr}")
