"""Grading a class: hand-ins read safely, grouped by student, checked in a batch, written to a gradebook.

- :mod:`.handin_files`: one hand-in's files (a folder, a zip, a file) listed and read without trusting them.
- :mod:`.lms_names`: who handed a file in, from an LMS export's naming conventions.
- :mod:`.discovery`: a command line's paths turned into the batch's submissions.
- :mod:`.batch`: the batch run, resumable, into ``grades.csv`` and ``grades.json``.
- :mod:`.pages`: each student's ``feedback.html`` and the class's ``summary.html``.

This package uses :mod:`cgfs.teaching.checking`; the reverse never holds.
"""

import lazy_loader

__getattr__, __dir__, __all__ = lazy_loader.attach_stub(__name__, __file__)
