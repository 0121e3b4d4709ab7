"""Exercise specs, one module per lesson: ``lessonNN.py`` defines ``EXERCISES: list[Exercise]``.

The registry (:mod:`impedlib.grading.registry`) imports a lesson module the first time one of its
exercises is asked for, so importing this package is cheap.
"""
