# The sandbox's public face (lazy_loader reads this file; see isolation/__init__.py).

from .limits import Interrupted, Limits, SandboxError, SandboxLevelError, SandboxResult
from .mounts import View
from .probing import preflight, probe
from .sandbox import run
