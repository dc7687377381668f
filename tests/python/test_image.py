"""comp.Image and numpy: zero copy out, the wrap-or-copy rule in, windows, errors."""

import gc
import unittest

import numpy

import comp
from support import hard_case


class ZeroCopyOut(unittest.TestCase):
    def test_view_shares_memory_and_writes_are_seen_by_comp(self):
        img = comp.Image(4, 3)
        view = numpy.asarray(img)
        self.assertEqual(view.shape, (3, 4, 4))
        self.assertEqual(view.dtype, numpy.float32)
        self.assertTrue(numpy.shares_memory(view, numpy.asarray(img)))
        view[1, 2] = (0.25, 0.5, 0.125, 0.5)
        self.assertEqual(img.at(2, 1), (0.25, 0.5, 0.125, 0.5))
        # comp computes from the written pixel: over opaque black keeps it, alpha becomes 1.
        black = comp.Image(numpy.tile(numpy.array([0, 0, 0, 1], numpy.float32), (3, 4, 1)))
        self.assertEqual(comp.over(img, black).at(2, 1), (0.25, 0.5, 0.125, 1.0))

    def test_view_keeps_the_image_alive(self):
        view = numpy.asarray(comp.dissolve(comp.Image(numpy.ones((2, 2, 4), numpy.float32)), 0.5))
        gc.collect()
        self.assertTrue((view == 0.5).all())

    def test_result_of_an_operator_is_viewed_not_copied(self):
        a = comp.Image(numpy.full((8, 8, 4), 0.5, numpy.float32))
        r = comp.over(a, a)
        v1, v2 = numpy.asarray(r), numpy.asarray(r)
        self.assertTrue(numpy.shares_memory(v1, v2))


class ArraysIn(unittest.TestCase):
    def test_contiguous_float32_is_wrapped(self):
        array = hard_case(5, 7, seed=1)
        img = comp.Image(array)
        self.assertTrue(numpy.shares_memory(numpy.asarray(img), array))
        array[0, 0] = (0.1, 0.2, 0.3, 0.4)  # the Image sees the array's own memory
        self.assertEqual(img.at(0, 0), tuple(numpy.float32(v) for v in (0.1, 0.2, 0.3, 0.4)))

    def test_wrapped_array_outlives_its_name(self):
        img = comp.Image(numpy.full((3, 3, 4), 0.25, numpy.float32))
        gc.collect()
        self.assertEqual(img.at(1, 1), (0.25,) * 4)

    def test_windows_and_bottom_up_views_are_wrapped(self):
        big = hard_case(20, 24, seed=3)
        b = hard_case(9, 12, seed=4)
        for what, view in {"window": big[5:14, 6:18], "bottom-up": big[::-1][2:11, 3:15],
                           "padded rows": numpy.pad(big, ((0, 0), (0, 3), (0, 0)))[:9, :12]}.items():
            with self.subTest(what):
                img = comp.Image(view)
                self.assertTrue(numpy.shares_memory(numpy.asarray(img), view))
                self.assertTrue(numpy.array_equal(numpy.asarray(img), view))
                copied = comp.Image(view, copy=True)
                wrapped_result = numpy.asarray(comp.over(img, comp.Image(b)))
                copied_result = numpy.asarray(comp.over(copied, comp.Image(b)))
                self.assertEqual(wrapped_result.tobytes(), copied_result.tobytes())

    def test_copy_when_asked_or_not_usable_as_is(self):
        array = hard_case(6, 8, seed=2)
        cases = {
            "copy=True": (array, {"copy": True}),
            "strided": (array[:, ::2], {}),
            "Fortran order": (numpy.asfortranarray(array), {}),
        }
        readonly = array.copy()
        readonly.setflags(write=False)
        cases["read-only"] = (readonly, {})
        for what, (a, kw) in cases.items():
            with self.subTest(what):
                img = comp.Image(a, **kw)
                self.assertFalse(numpy.shares_memory(numpy.asarray(img), a))
                self.assertTrue(numpy.array_equal(numpy.asarray(img), a))

    def test_windows_origin_and_channels(self):
        img = comp.Image(numpy.zeros((2, 3, 4), numpy.float32), display=(0, 0, 10, 8), origin=(4, 5))
        self.assertEqual(tuple(img.data), (4, 5, 7, 7))
        self.assertEqual(img.display, comp.Box(0, 0, 10, 8))
        self.assertEqual(img.channels, ["R", "G", "B", "A"])
        self.assertIsNone(img.z)
        self.assertEqual(img.at(0, 0), (0, 0, 0, 0))

    def test_wrong_dtype_is_a_type_error(self):
        for dtype in (numpy.float64, numpy.float16, numpy.uint8, numpy.int32):
            with self.subTest(dtype=dtype), self.assertRaisesRegex(TypeError, "float32"):
                comp.Image(numpy.zeros((2, 2, 4), dtype))

    def test_wrong_shape_is_a_value_error(self):
        for shape in ((2, 2, 3), (2, 2), (4,), (1, 2, 2, 4)):
            with self.subTest(shape=shape), self.assertRaisesRegex(ValueError, r"\(height, width, 4\)"):
                comp.Image(numpy.zeros(shape, numpy.float32))

    def test_not_an_image_is_a_type_error(self):
        with self.assertRaises(TypeError):
            comp.over(comp.Image(1, 1), "not an image")
        with self.assertRaises(TypeError):
            comp.Image("not an array")

    def test_bad_box_is_a_value_error(self):
        with self.assertRaises((ValueError, TypeError)):
            comp.Image(numpy.zeros((1, 1, 4), numpy.float32), display=(0, 0, 1))


class Depth(unittest.TestCase):
    def test_depth_pass_has_z_as_a_view(self):
        scene = {
            "image": {"width": 16, "height": 16},
            "camera": {"lookat": {"eye": [0.5, 0.5, 3], "at": [0.5, 0.5, 0]}},
            "objects": [{"name": "Quad", "type": "quad", "lit": False, "color": [1, 0, 0]}],
        }
        img = comp.render(scene, "depth")
        self.assertEqual(img.channels, ["R", "G", "B", "A", "Z"])
        z = img.z
        self.assertEqual(z.shape, (img.data.height, img.data.width))
        self.assertEqual(z.dtype, numpy.float32)
        self.assertTrue(numpy.shares_memory(z, img.z))
        self.assertTrue(numpy.isfinite(z).any())


if __name__ == "__main__":
    unittest.main()
