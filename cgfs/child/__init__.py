"""What runs inside the grading sandbox, and the plain data both sides exchange.

A submission is graded in a child process that holds nothing but this
package, the student API (:mod:`cgfs.vector`, :mod:`cgfs.interval`,
:mod:`cgfs.errors`, :mod:`cgfs.scene`, :mod:`cgfs.options`,
:mod:`cgfs.pixels`), the standard library and numpy; ``docs/sandbox.md`` has
the list and a test holds a real sandbox to it.  The reference functions the
student's code calls by name arrive as source text in the request, without
the function being graded (:mod:`cgfs.teaching.material.contract`).

- :mod:`.contract`  the chapter's graded functions: parameters, result kinds
- :mod:`.wire`      scenes, options and tasks as JSON
- :mod:`.answers`   a function's result as an answer (the one rule for types)
- :mod:`.binding`   a student's file bound in among the reference's functions
- :mod:`.record`    the step-through's recording of one pixel
- :mod:`.protocol`  the messages of the reply pipe
- :mod:`.main`      the child's loop

Nothing here imports the listings, the renderers or the rest of
:mod:`cgfs.teaching`; the trusted side imports these modules too, so both
sides read and write one format.
"""
