"""Threads: two Python threads evaluating at once get the single-threaded results, and the
GIL is released while comp works (another Python thread runs meanwhile)."""

import threading
import time
import unittest

import numpy

import comp
from support import hard_case


def chain(layers):
    g = comp.Graph()
    root = g.input(layers[-1])
    for layer in reversed(layers[:-1]):
        root = g.over(g.input(layer), root)
    return g, root


class Threads(unittest.TestCase):
    def setUp(self):
        self.layers = [comp.Image(hard_case(256, 384, seed=k)) for k in range(6)]

    def test_two_threads_at_once(self):
        g, root = chain(self.layers)
        want = numpy.asarray(g.evaluate(root, threads=1)).copy()
        script = comp.compile("(L0 over L1) xor (L2 atop L3)")
        bound = {f"L{k}": self.layers[k] for k in range(4)}
        want_script = numpy.asarray(script.evaluate(threads=1, **bound)).copy()
        failures = []

        def work(k):
            for _ in range(10):
                got = numpy.asarray(g.evaluate(root, threads=2))
                got_s = numpy.asarray(script.evaluate(threads=2, **bound))
                if not (numpy.array_equal(got.view(numpy.uint32), want.view(numpy.uint32))
                        and numpy.array_equal(got_s.view(numpy.uint32), want_script.view(numpy.uint32))):
                    failures.append(k)

        threads = [threading.Thread(target=work, args=(k,)) for k in range(2)]
        for t in threads:
            t.start()
        for t in threads:
            t.join()
        self.assertEqual(failures, [])

    def test_gil_is_released_during_evaluation(self):
        # Another Python thread notes the time as fast as it can. Were the GIL held during
        # evaluate(), it could run only just before or just after the call (one switch
        # interval, 5 ms), never in the middle of a call this long.
        big = [comp.Image(numpy.full((2048, 2048, 4), 0.5, numpy.float32)) for _ in range(8)]
        g, root = chain(big)
        stamps = []
        stop = threading.Event()

        def spin():
            while not stop.is_set():
                stamps.append(time.perf_counter())

        t = threading.Thread(target=spin)
        t.start()
        try:
            time.sleep(0.01)
            t0 = time.perf_counter()
            g.evaluate(root, threads=1)  # one call: between calls the GIL may change hands anyway
            t1 = time.perf_counter()
        finally:
            stop.set()
            t.join()
        self.assertGreater(t1 - t0, 0.03, "the call is too short for this test")
        lo, hi = t0 + 0.4 * (t1 - t0), t1 - 0.4 * (t1 - t0)
        self.assertTrue(any(lo < s < hi for s in stamps), "no Python code ran while comp evaluated: the GIL was held")


if __name__ == "__main__":
    unittest.main()
