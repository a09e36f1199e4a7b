"""Checking one submission: its functions run in children, judged against the reference, the mistake named.

- :mod:`.checker`: the :class:`~.checker.Checker`, which coordinates the steps below for one submission
  or a whole batch, and the report it returns.
- :mod:`.runner`: a submission's tasks run in sandboxed children, their answers read back.
- :mod:`.answers`: what a child's answer may be, decoded and compared.
- :mod:`.diagnosis`: which catalogued mistakes explain a function's answers.
- :mod:`.reuse`: a submission that reaches for cgfs's own implementation, named kindly.
- :mod:`.report_views`: a report as terminal lines, JSON, images and HTML.

Grading (:mod:`cgfs.teaching.grading`) uses this package; nothing here knows of a batch, a gradebook or an LMS.
"""

import lazy_loader

__getattr__, __dir__, __all__ = lazy_loader.attach_stub(__name__, __file__)
