"""Chapter 5, "Extending the Raytracer": your functions (the camera, listing 5-1).

Write each function below, one exercise at a time, and check it with

    cgfs check chapter5.py --exercise 5.1      (or 5.2)

A function that still raises NotImplementedError is replaced by the
reference's, so you can do the exercises in any order and the rest of the
raytracer (chapter 4's, with shadows and reflections) keeps working.  Your
functions call each other by name, as in the book's pseudocode: camera_ray
may call multiply_mv and canvas_to_viewport.

What you may use (see docs/teaching.md, "The student API"):
- scene.camera_position: where the camera is, a 3-tuple
- scene.camera_rotation: its orientation, a 3 x 3 matrix given as three rows
  ((r00, r01, r02), (r10, r11, r12), (r20, r21, r22)); use it as given (the
  camera demo writes cos 45 as 0.7071)
- scene.viewport_width, scene.viewport_height, scene.projection_distance,
  options.width, options.height (the canvas)
- canvas_to_viewport(x, y, scene, options): chapter 2's CanvasToViewport
- cgfs.vector: add, subtract, scale, dot, length on 3-tuples

Vectors are tuples of three floats; return plain floats and tuples.
"""

from cgfs.vector import add, dot, scale, subtract  # noqa: F401


def multiply_mv(M, v):
    """MultiplyMV: the 3 x 3 matrix M (three rows) times the vector v.

    Component i of the result is row i of M times v:
    M[i][0] * v[0] + M[i][1] * v[1] + M[i][2] * v[2].  Return a 3-tuple.
    """
    raise NotImplementedError


def camera_ray(x, y, scene, options):
    """The main loop's ray through canvas (x, y) with the camera placed and turned (listing 5-1).

    Return (O, D): O is the camera's position, and D is the camera's
    rotation times CanvasToViewport(x, y).  D is not normalized.
    """
    raise NotImplementedError
