"""The one-pixel step-through: every listing call behind a pixel as a tree, and pictures of its rays.

- :mod:`.pixel_trace`: the reference's and a submission's call trees for one pixel, and where they part.
- :mod:`.ray_pictures`: the rays of a tree drawn as SVG (from the camera and from above) in a page.
"""

import lazy_loader

__getattr__, __dir__, __all__ = lazy_loader.attach_stub(__name__, __file__)
