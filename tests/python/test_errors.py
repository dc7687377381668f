"""Errors: comp.ScriptError with line and column, comp.IoError naming the file, comp.Error
for windows and bad graphs, ValueError for bad arguments; never a crash."""

import os
import unittest
import warnings

import numpy

import comp
from support import TempDirTest


class ScriptErrors(unittest.TestCase):
    def test_syntax_error_has_line_column_and_formatted_message(self):
        with self.assertRaises(comp.ScriptError) as cm:
            comp.compile("X = A over B\nY = (X over ) in B", name="shot.comp")
        e = cm.exception
        self.assertEqual((e.line, e.column), (2, 13))
        self.assertEqual(e.code, "E104")
        self.assertIn("shot.comp: line 2", str(e))
        self.assertIn("^", str(e))  # the caret under the problem
        self.assertIsInstance(e, comp.Error)
        self.assertEqual(e.diagnostics[0].code, "E104")

    def test_a_name_the_script_defines_is_not_taken_for_an_input(self):
        with self.assertRaises(comp.ScriptError) as cm:
            comp.compile("X = A over\nX")
        # The script's own "X is used before it is defined", not "X is already bound".
        self.assertEqual(cm.exception.code, "E201")

    def test_unbound_input_is_the_scripts_undefined_name(self):
        script = comp.compile("A over B")
        with self.assertRaises(comp.ScriptError) as cm:
            script.evaluate(A=comp.Image(2, 2))
        self.assertEqual((cm.exception.code, cm.exception.line, cm.exception.column), ("E201", 1, 8))

    def test_unused_binding_is_a_warning(self):
        img = comp.Image(2, 2)
        with warnings.catch_warnings(record=True) as w:
            warnings.simplefilter("always")
            comp.compile("A over B").evaluate(A=img, B=img, Extra=img)
        self.assertTrue(any("W301" in str(x.message) for x in w), [str(x.message) for x in w])

    def test_per_frame_range_error_at_evaluation(self):
        script = comp.compile("dissolve(A, frame / 10)")
        script.evaluate(A=comp.Image(2, 2), frame=5)
        with self.assertRaises(comp.ScriptError) as cm:
            script.evaluate(A=comp.Image(2, 2), frame=12)
        self.assertGreater(cm.exception.line, 0)

    def test_binding_of_the_wrong_type(self):
        with self.assertRaises(TypeError):
            comp.compile("A over A").evaluate(A=3)


class FileErrors(TempDirTest):
    def test_missing_file_names_it(self):
        missing = self.path("nope.exr")
        with self.assertRaises(comp.IoError) as cm:
            comp.read(missing)
        self.assertEqual(cm.exception.path, missing)
        self.assertIn(missing, str(cm.exception))
        with self.assertRaises(comp.Error):
            comp.compile("A over A").evaluate(A=missing)

    def test_unwritable_path_and_nothing_half_written(self):
        bad = self.path(os.path.join("no-such-folder", "out.exr"))
        with self.assertRaises(comp.Error) as cm:
            comp.write(comp.Image(2, 2), bad)
        self.assertIn("no-such-folder", str(cm.exception))
        self.assertEqual(os.listdir(self.tmp), [])

    def test_bad_scene_names_the_field(self):
        with self.assertRaisesRegex(comp.Error, "objects"):
            comp.render({"image": {"width": 8, "height": 8}, "objects": [{"type": "teapot"}]})
        with self.assertRaises(comp.Error):
            comp.render(self.path("missing.json"))
        scene = {"image": {"width": 8, "height": 8}, "objects": [{"name": "Q", "type": "quad"}]}
        with self.assertRaisesRegex(comp.Error, "Qq"):
            comp.render(scene, objects=["Qq"])
        with self.assertRaisesRegex(ValueError, "pass"):
            comp.render(scene, "colour")


class WindowAndArgumentErrors(unittest.TestCase):
    def test_display_windows_that_differ_take_bs_frame(self):
        # As Nuke's Merge: the result has the frame of B, the right operand (docs/language.md).
        out = comp.over(comp.Image(2, 2), comp.Image(3, 2))
        self.assertEqual(out.display, comp.Image(3, 2).display)
        g = comp.Graph()
        a, b = g.input(comp.Image(2, 2)), g.input(comp.Image(4, 4))
        self.assertEqual(g.evaluate(g.over(a, b)).display, comp.Image(4, 4).display)

    def test_bad_node_threads_and_parameters(self):
        g = comp.Graph()
        with self.assertRaisesRegex(comp.Error, "no node"):
            g.evaluate(42)
        with self.assertRaises(ValueError):
            comp.over(comp.Image(1, 1), comp.Image(1, 1), threads=-1)
        with self.assertRaisesRegex(comp.Error, "finite"):
            comp.dissolve(comp.Image(1, 1), float("nan"))
        with self.assertRaises(ValueError):
            comp.composite("overr", comp.Image(1, 1), comp.Image(1, 1))
        with self.assertRaises(ValueError):
            g.evaluate(g.input(comp.Image(1, 1)), precision="half")


if __name__ == "__main__":
    unittest.main()
