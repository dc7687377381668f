"""comp: Porter-Duff compositing of premultiplied, linear, float32 RGBA images.

    import comp, numpy
    a, b = comp.read("fg.exr"), comp.read("bg.exr")
    comp.write(comp.over(a, b), "out.exr")
    pixels = numpy.asarray(a)            # (H, W, 4) float32 view of a's data window, no copy

    g = comp.Graph()                     # a whole DAG, evaluated in one fused pass
    d = g.over(g.darken(g.input(a), 0.8), g.input(b))
    out = g.evaluate(d, threads=2)

    comp.compile("(A in C) over B").evaluate(A=a, B="b.exr", C=c)
    comp.render("scene.json", pass_="color", objects=["Planet"])

The compiled part is comp._comp (libcomp/python/*.cpp); docs/python.md is the guide: the
zero-copy rule, errors, threads. Every operator's docstring gives its formula
(help(comp.over)), taken from the operator table comp::binary_ops().
"""

import json as _json
import os as _os

from . import _comp
from ._comp import *  # noqa: F401,F403 (the API is the compiled module's)
from ._comp import Scene

__version__ = _comp.__version__


def render(scene, pass_="color", *, objects=None, lights=None, samples=0, threads=0):
    """Renders a scene with comp's rasterizer and returns the layer as a comp.Image.

    scene: a comp.Scene, a scene file's path, or a dict in the scene format
    (docs/scene-format.md; relative mesh and texture paths start from the working
    directory). pass_: 'color', 'shadow', 'matte' or 'depth' (Z in the result's .z).
    objects / lights: names (None: all). samples: per pixel (0: the scene's own).
    Runs without the GIL; comp.Error names the file and field of a bad scene.
    """
    if isinstance(scene, dict):
        scene = Scene.from_json(_json.dumps(scene), _os.path.join(_os.getcwd(), "<dict>"))
    elif not isinstance(scene, Scene):
        scene = Scene(scene)
    return scene.render(pass_, objects=objects, lights=lights, samples=samples, threads=threads)


__all__ = [n for n in dir(_comp) if not n.startswith("_")] + ["render", "__version__"]
