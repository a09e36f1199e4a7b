# Grading's public face (lazy_loader reads this file; see grading/__init__.py).

from .batch import grade_batch
from .discovery import discover
