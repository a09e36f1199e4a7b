# The step-through's public face (lazy_loader reads this file; see stepthrough/__init__.py).

from .pixel_trace import PixelTrace, trace
