"""The MCAP side of the log files: container writer, JSON and ROS 2 profiles, sink and reader.

:class:`~auvctl.sinks.mcap.sink.McapSink` writes, :func:`~auvctl.sinks.mcap.reader.read_mcap`
reads (also a file cut short). Nothing here imports rerun. See ``docs/logs.md``.
"""
