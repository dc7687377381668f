"""comp from Python: two layers rendered by comp's rasterizer over a sky made in numpy.

    PYTHONPATH=build/python python3 examples/08-python/composite.py -o python.png

Ball and Glass come from layers.json (comp.Scene.render), the sky is a vertical gradient
built as a numpy array and wrapped as a comp.Image without copying, and the three are
composited by one fused comp.Graph: Glass over (Ball over Sky).
"""

import argparse
import os

import numpy

import comp

HERE = os.path.dirname(os.path.abspath(__file__))


def sky(width, height):
    """An opaque vertical gradient, deep blue at the top to warm orange at the horizon:
    premultiplied linear RGBA, (height, width, 4) float32."""
    t = numpy.linspace(0.0, 1.0, height, dtype=numpy.float32)[:, None, None]
    top = numpy.array([0.02, 0.05, 0.25, 1.0], dtype=numpy.float32)
    horizon = numpy.array([0.9, 0.45, 0.15, 1.0], dtype=numpy.float32)
    rows = top + t * (horizon - top)
    return numpy.ascontiguousarray(numpy.broadcast_to(rows, (height, width, 4)))


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("-o", "--output", default="python.png")
    parser.add_argument("--data-type", default=None, help="half, float, uint8, uint16 (default: the format's)")
    args = parser.parse_args()

    scene = comp.Scene(os.path.join(HERE, "layers.json"))
    ball = scene.render("color", objects=["Ball"])
    glass = scene.render("color", objects=["Glass"])
    frame = scene.display
    background = comp.Image(sky(frame.width, frame.height), display=frame)

    g = comp.Graph()
    result = g.over(g.input(glass, "Glass"), g.over(g.input(ball, "Ball"), g.input(background, "Sky")))
    comp.write(g.evaluate(result), args.output, data_type=args.data_type)


if __name__ == "__main__":
    main()
