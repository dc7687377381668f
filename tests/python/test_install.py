"""`cmake --install` puts the package under the prefix's lib/python3.X/dist-packages, where
it imports (and finds libcomp through its RPATH) without the build tree."""

import os
import subprocess
import sys
import unittest

from support import TempDirTest


class Install(TempDirTest):
    def test_installed_module_imports_and_composites(self):
        binary, cmake = os.environ.get("COMP_BINARY_DIR"), os.environ.get("CMAKE_COMMAND", "cmake")
        if not binary:
            self.skipTest("COMP_BINARY_DIR is not set (run through ctest)")
        prefix = self.path("prefix")
        r = subprocess.run([cmake, "--install", binary, "--prefix", prefix], capture_output=True, text=True)
        self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
        site = os.path.join(prefix, "lib", f"python{sys.version_info.major}.{sys.version_info.minor}", "dist-packages")
        self.assertTrue(os.path.exists(os.path.join(site, "comp", "__init__.pyi")))
        code = (
            "import comp, numpy; a = comp.Image(numpy.full((1, 1, 4), 0.5, numpy.float32)); "
            "print(comp.__file__); print(comp.over(a, a).at(0, 0))"
        )
        env = dict(os.environ, PYTHONPATH=site)
        r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, cwd=self.tmp)
        self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
        self.assertTrue(r.stdout.startswith(site), r.stdout)
        self.assertIn("(0.75, 0.75, 0.75, 0.75)", r.stdout)


if __name__ == "__main__":
    unittest.main()
