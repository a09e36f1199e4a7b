# The checker's public face (lazy_loader reads this file; see checking/__init__.py).

from .checker import Checker, CheckReport
