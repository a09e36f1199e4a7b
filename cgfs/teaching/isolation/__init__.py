"""Running untrusted code: one sandboxed child at a time, with limits, and nothing of it left afterwards.

Nothing here knows what a child computes: no chapter, no check, no grade.
The door is :mod:`.sandbox` (:func:`~.sandbox.run` and the names a caller
needs); behind it, one concern per module:

- :mod:`.limits`: what a child may use, and what comes back (results, causes, errors).
- :mod:`.levels` and :mod:`.probing`: the isolation levels, and which works here.
- :mod:`.helper`: the first program in every child, which confines it.
- :mod:`.mounts`: what a child sees of the file system.
- :mod:`.supervisor`: one child started, stopped at its limits, its end judged; :mod:`.streams` pumps its pipes.
- :mod:`.cleanup`: what a job's uid left, removed.
- :mod:`.child_runtime`: the folder a child imports from, and its interpreter.
- the kernel's mechanisms: :mod:`.uid_leases`, :mod:`.cgroups`, :mod:`.landlock`, :mod:`.seccomp`,
  :mod:`.kernel_objects`.
"""

import lazy_loader

__getattr__, __dir__, __all__ = lazy_loader.attach_stub(__name__, __file__)
