"""The API's documentation keeps up with the code: each operator's docstring carries the
formula of the operator table (as `comp --list-operators` prints it), and the type stub
names everything the module offers."""

import ast
import os
import subprocess
import unittest

import comp
from support import COMP_EXE


class Documentation(unittest.TestCase):
    def test_docstrings_give_the_tables_formulas(self):
        listing = subprocess.run([COMP_EXE, "--list-operators"], capture_output=True, text=True).stdout if COMP_EXE else ""
        rows = comp.operators()
        self.assertEqual(len([r for r in rows if r["kind"] == "binary"]), 13)
        for row in rows:
            with self.subTest(row["name"]):
                doc = getattr(comp, row["name"]).__doc__
                self.assertIn(row["formula"], doc)
                self.assertIn(row["formula"], getattr(comp.Graph, row["name"]).__doc__)
                if listing:
                    self.assertIn(row["formula"], listing)
        self.assertIn("A + (1-aA)*B", comp.over.__doc__)
        self.assertIn("comp.Image", comp.over.__doc__)  # the name users import, not comp._comp

    def test_stub_names_every_public_name(self):
        stub = os.path.join(os.path.dirname(comp.__file__), "__init__.pyi")
        with open(stub) as f:
            tree = ast.parse(f.read())
        names = {n.name for n in tree.body if isinstance(n, (ast.FunctionDef, ast.ClassDef))}
        names |= {t.id for n in tree.body if isinstance(n, (ast.Assign, ast.AnnAssign))
                  for t in (n.targets if isinstance(n, ast.Assign) else [n.target]) if isinstance(t, ast.Name)}
        public = {n for n in comp.__all__}
        self.assertEqual(public - names, set(), "in the module but not in comp/__init__.pyi")

    def test_version(self):
        self.assertRegex(comp.__version__, r"^\d+\.\d+\.\d+$")


if __name__ == "__main__":
    unittest.main()
