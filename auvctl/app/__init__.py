"""The app layer: planning runs from scenarios, executing them, writing what they leave.

``run``, ``compare``, ``sweep``, ``tune`` and ``report`` are thin uses of it; the CLI and the
Python API call it and nothing below it.
"""
