"""Gradescope: the autograder zip cgfs builds, and what runs inside it for each submission.

See :mod:`.autograder`.  It grades through :mod:`cgfs.teaching.grading` and
writes Gradescope's ``results.json``.
"""
