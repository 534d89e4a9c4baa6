"""The Rerun side of the log files: entities, blueprints, the recorder, its worker process, the
sink, the overlay of several runs and the reader. Importing this package imports no rerun; the
modules that need it (entities, blueprint, recorder, overlay, reader) import it themselves.
See ``docs/logs.md``.
"""
