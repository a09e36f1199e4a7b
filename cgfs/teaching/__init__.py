"""The teaching harness: exercises, checks, the one-pixel step-through and grading.

Chapters are data: the engine takes every chapter fact (the graded functions,
the reference's listing modules, the starter's name, the exercises, probes and
mistake catalogue, and what a helpers module says the functions mean) from the
chapter's folder in :mod:`cgfs.chapters`, or from a course's own folder, and
names no chapter itself.  See ``docs/teaching.md``, "Adding a chapter".
"""
