"""The teaching harness: exercises, checks, the one-pixel step-through and grading.

Chapter-agnostic: it reads a chapter's material (manifests, probes, the
mistake catalogue) from :mod:`cgfs.chapters`.  See ``docs/teaching.md``.
"""
