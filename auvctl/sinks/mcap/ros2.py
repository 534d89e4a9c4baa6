"""The ROS 2 MCAP profile: CDR messages with ``ros2msg`` schemas, as ``ros2 bag`` writes them.

==========================  ===========================  ==================================
topic                       type                         per logged sample unless noted
==========================  ===========================  ==================================
/auv/state                  auvctl_msgs/msg/State        header, step, t, x..psi, u..r
/auv/reference              auvctl_msgs/msg/Reference    header, x, y, z, psi
/auv/error                  auvctl_msgs/msg/Error        header, x, y, z, psi
/auv/control                auvctl_msgs/msg/Control      header, commanded, actuator,
                                                         disturbance, applied (Dof4 each)
/auv/current                auvctl_msgs/msg/Current      header, x, y (world frame)
/auv/info                   auvctl_msgs/msg/Info         header, labels, values
/tf                         tf2_msgs/msg/TFMessage       world -> base_link
/auv/pose                   geometry_msgs/msg/PoseStamped  the vehicle's pose in world
/auv/path/travelled         nav_msgs/msg/Path            per chunk: the new path points
/auv/path/reference         nav_msgs/msg/Path            per chunk: the new path points
/auv/path/travelled_whole   nav_msgs/msg/Path            once, at close, stamped at the first
/auv/path/reference_whole   nav_msgs/msg/Path            sample: the whole path
==========================  ===========================  ==================================

Every header has ``stamp`` = the sim time and ``frame_id`` = ``world``. The message
definitions ship in ``msg/`` (``<package>.<Name>.msg``): the standard types as ROS 2 defines them
and ours, documented. A schema's text is its type's definition followed by those of its
dependencies, each after a line of 80 ``=`` and ``MSG: <package>/<Name>`` (rosbag2's layout).

Per-sample messages have a size fixed for the run (their strings and sequence lengths do not
change), so they are encoded by whole chunks with numpy (:class:`CdrLayout`): CDR little-endian
with its 4-byte encapsulation header, every primitive aligned to its size from the end of that
header. The paths, a few messages, are encoded by ``mcap-ros2-support``.
"""

from __future__ import annotations

from collections.abc import Callable
from functools import cache
from importlib import resources
from typing import Any

import numpy as np

from auvctl.sim.trajectory import CHANNELS
from auvctl.sinks.base import BODY_FRAME, CONTROL_KINDS, WORLD_FRAME
from auvctl.sinks.mcap.writer import McapFileWriter, Records, fixed_records

SEPARATOR = "=" * 80
CDR_LE = b"\x00\x01\x00\x00"  # encapsulation: plain CDR, little-endian


@cache
def definition(type_name: str) -> str:
    """The shipped ``.msg`` text of ``pkg/msg/Name`` (or ``pkg/Name``).

    Parameters
    ----------
    type_name : str
        The ROS 2 type, e.g. ``geometry_msgs/msg/PoseStamped`` or ``std_msgs/Header``.

    Returns
    -------
    str
        The content of ``msg/<pkg>.<Name>.msg`` (cached).

    Raises
    ------
    FileNotFoundError
        A type we do not ship.
    """
    pkg, name = type_name.split("/")[0], type_name.split("/")[-1]
    return resources.files("auvctl.sinks.mcap").joinpath("msg", f"{pkg}.{name}.msg").read_text()


def _dependencies(type_name: str) -> list[str]:
    """The complex field types of a definition, in order (``pkg/Name``)."""
    out = []
    for line in definition(type_name).splitlines():
        line = line.split("#", 1)[0].strip()
        if not line:
            continue
        ftype = line.split()[0].split("[")[0]
        if "/" in ftype and ftype not in out:
            out.append(ftype)
    return out


def schema_text(type_name: str) -> str:
    """The ``ros2msg`` schema of ``pkg/msg/Name``: its definition, then every dependency's (depth
    first, each once) after a separator line and ``MSG: pkg/Name``.

    Parameters
    ----------
    type_name : str
        The ROS 2 type, e.g. ``nav_msgs/msg/Path``.

    Returns
    -------
    str
        The schema record's text, as rosbag2 writes it.

    Raises
    ------
    FileNotFoundError
        The type, or one of its dependencies, is not shipped.
    """
    seen: list[str] = []

    def visit(t: str) -> None:
        for dep in _dependencies(t):
            if dep not in seen:
                seen.append(dep)
                visit(dep)

    visit(type_name)
    parts = [definition(type_name)]
    parts += [f"{SEPARATOR}\nMSG: {dep}\n{definition(dep)}" for dep in seen]
    return "".join(parts)


class CdrLayout:
    """The CDR bytes of a message whose layout is fixed for the run: constants and numeric columns.

    Built field by field in the message definition's order (each builder method returns the
    layout, so calls chain): the constant bytes are kept, with the offset of each field filled
    from a column per sample by :meth:`encode`.
    """

    def __init__(self) -> None:
        self._const = bytearray(CDR_LE)
        self._fields: list[tuple[int, str, str]] = []  # (offset, numpy type, column)

    def _align(self, n: int) -> None:
        self._const += b"\x00" * ((-(len(self._const) - len(CDR_LE))) % n)

    def number(self, dtype: str, column: str | None = None, value: float = 0) -> CdrLayout:
        """A primitive: from ``column`` per sample, or the constant ``value``.

        Parameters
        ----------
        dtype : str
            The numpy type of the CDR primitive, little-endian (``"<f8"``, ``"<u4"``, ``"<i4"``,
            ``"<u8"``); the field is aligned to its size.
        column : str, optional
            The column (:mod:`auvctl.sinks.columns` name) filling the field per sample; None:
            a constant.
        value : float
            The constant's value (ignored when ``column`` is given).

        Returns
        -------
        CdrLayout
            This layout.
        """
        size = np.dtype(dtype).itemsize
        self._align(size)
        if column is not None:
            self._fields.append((len(self._const), dtype, column))
        self._const += np.array([value], dtype=dtype).tobytes()
        return self

    def string(self, text: str) -> CdrLayout:
        """A constant string (length with its NUL, bytes, NUL).

        Parameters
        ----------
        text : str
            The string, UTF-8 encoded.

        Returns
        -------
        CdrLayout
            This layout.
        """
        raw = text.encode() + b"\x00"
        self.number("<u4", value=len(raw))
        self._const += raw
        return self

    def header(self) -> CdrLayout:
        """``std_msgs/Header``: the sample's sim time, frame ``world``.

        Returns
        -------
        CdrLayout
            This layout.
        """
        return self.number("<i4", "sec").number("<u4", "nsec").string(WORLD_FRAME)

    def doubles(self, columns) -> CdrLayout:
        """float64 fields from columns.

        Parameters
        ----------
        columns : iterable of str
            The columns filling consecutive float64 fields, in order.

        Returns
        -------
        CdrLayout
            This layout.
        """
        for c in columns:
            self.number("<f8", c)
        return self

    def encode(self, cols: dict[str, np.ndarray], m: int) -> np.ndarray:
        """The (m, size) payloads of ``m`` samples.

        Parameters
        ----------
        cols : dict of str to numpy.ndarray
            Column name -> values of shape ``(m,)``; must hold every column of the layout.
        m : int
            Number of samples.

        Returns
        -------
        numpy.ndarray
            uint8 of shape ``(m, size)``: row ``i`` is sample ``i``'s CDR payload, encapsulation
            header included.
        """
        size = len(self._const)
        out = np.empty((m, size), dtype=np.uint8)
        out[:] = np.frombuffer(bytes(self._const), dtype=np.uint8)
        for offset, dtype, column in self._fields:
            n = np.dtype(dtype).itemsize
            out[:, offset : offset + n] = np.asarray(cols[column], dtype=dtype).reshape(m, 1).view(np.uint8)
        return out


def _cols(array: str) -> list[str]:
    return [f"{array}.{lab}" for lab in CHANNELS[array].labels]


def layouts(info_keys: list[tuple[str, tuple[str, ...]]]) -> dict[str, tuple[str, CdrLayout]]:
    """Topic -> (type, layout) of the per-sample topics, in their order within a sample.

    Parameters
    ----------
    info_keys : list of (str, tuple of str)
        The controller's diagnostics, ``(name, labels)``; empty: no ``/auv/info`` topic. Its
        labels are written as ``name.label``.

    Returns
    -------
    dict of str to (str, CdrLayout)
        Topic -> its ROS 2 type name and its layout.
    """
    control = CdrLayout().header()
    for array in CONTROL_KINDS.values():
        control.doubles(_cols(array))
    out = {
        "/auv/state": (
            "auvctl_msgs/msg/State",
            CdrLayout().header().number("<u8", "step").number("<f8", "t").doubles(_cols("eta") + _cols("nu")),
        ),
        "/auv/reference": ("auvctl_msgs/msg/Reference", CdrLayout().header().doubles(_cols("ref"))),
        "/auv/error": ("auvctl_msgs/msg/Error", CdrLayout().header().doubles(_cols("error"))),
        "/auv/control": ("auvctl_msgs/msg/Control", control),
        "/auv/current": ("auvctl_msgs/msg/Current", CdrLayout().header().doubles(_cols("current"))),
    }
    if info_keys:
        labels = [f"{name}.{lab}" for name, labs in info_keys for lab in labs]
        info = CdrLayout().header().number("<u4", value=len(labels))
        for lab in labels:
            info.string(lab)
        info.number("<u4", value=len(labels))
        info.doubles([f"info.{name}.{lab}" for name, labs in info_keys for lab in labs])
        out["/auv/info"] = ("auvctl_msgs/msg/Info", info)
    tf = CdrLayout().number("<u4", value=1).header().string(BODY_FRAME).doubles(_cols("eta")[:3])
    tf.number("<f8").number("<f8").doubles(["q.z", "q.w"])
    pose = CdrLayout().header().doubles(_cols("eta")[:3]).number("<f8").number("<f8").doubles(["q.z", "q.w"])
    out["/tf"] = ("tf2_msgs/msg/TFMessage", tf)
    out["/auv/pose"] = ("geometry_msgs/msg/PoseStamped", pose)
    return out


PATH_TOPICS = ("/auv/path/travelled", "/auv/path/reference", "/auv/path/travelled_whole", "/auv/path/reference_whole")
PATH_TYPE = "nav_msgs/msg/Path"


class Ros2Profile:
    """Schemas, channels and CDR encoding of the ROS 2 profile (see the module docstring)."""

    header_profile = "ros2"
    message_encoding = "cdr"

    def __init__(self) -> None:
        self.ch: dict[str, int] = {}
        self._layouts: dict[str, tuple[str, CdrLayout]] = {}
        self._path_encoder: Callable[[Any], bytes] | None = None

    def register(self, w: McapFileWriter, info_keys: list[tuple[str, tuple[str, ...]]]) -> None:
        """Write the schema and channel records (before any message).

        Parameters
        ----------
        w : McapFileWriter
            The file's writer, its header written.
        info_keys : list of (str, tuple of str)
            The controller's diagnostics, ``(name, labels)`` in file order; empty: no
            ``/auv/info`` topic.
        """
        self._layouts = layouts(info_keys)
        schema_ids: dict[str, int] = {}
        topics = {t: name for t, (name, _) in self._layouts.items()} | dict.fromkeys(PATH_TOPICS, PATH_TYPE)
        for topic, type_name in topics.items():
            if type_name not in schema_ids:
                schema_ids[type_name] = w.add_schema(type_name, schema_text(type_name).encode(), "ros2msg")
            self.ch[topic] = w.add_channel(topic, schema_ids[type_name], self.message_encoding)

    def samples(self, cols: dict[str, np.ndarray], log_time: np.ndarray, seq: np.ndarray, arrow: bool) -> Records:
        """The per-sample messages of a chunk (the current's arrow is a JSON-profile picture).

        Parameters
        ----------
        cols : dict of str to numpy.ndarray
            The chunk's columns, each of shape ``(m,)`` (:func:`~auvctl.sinks.columns.sample_columns`).
        log_time : numpy.ndarray
            int64 of shape ``(m,)``: each sample's log time [ns].
        seq : numpy.ndarray
            int64 of shape ``(m,)``: each sample's sequence number (its step ``k``).
        arrow : bool
            Ignored: the ROS 2 profile draws no arrow (same signature as the JSON profile's).

        Returns
        -------
        Records
            The chunk's per-sample messages, sample by sample, in topic order.
        """
        m = int(log_time.shape[0])
        channels = [self.ch[t] for t in self._layouts]
        payloads = [layout.encode(cols, m) for _, layout in self._layouts.values()]
        return fixed_records(channels, payloads, log_time, seq)

    def _path(self, ns: int, points: np.ndarray) -> bytes:
        if self._path_encoder is None:
            from mcap_ros2._dynamic import serialize_dynamic

            self._path_encoder = serialize_dynamic(PATH_TYPE, schema_text(PATH_TYPE))[PATH_TYPE]
        assert self._path_encoder is not None
        stamp = {"sec": int(ns // 1_000_000_000), "nanosec": int(ns % 1_000_000_000)}
        header = {"stamp": stamp, "frame_id": WORLD_FRAME}
        poses = [
            {
                "header": header,
                "pose": {"position": {"x": x, "y": y, "z": z}, "orientation": {"x": 0.0, "y": 0.0, "z": 0.0, "w": 1.0}},
            }
            for x, y, z in np.asarray(points, dtype=float).tolist()
        ]
        return self._path_encoder({"header": header, "poses": poses})

    def start(self, ns: int, seq: int) -> Records:
        """Nothing at the first sample (no hull in ROS 2 messages).

        Parameters
        ----------
        ns : int
            The first logged sample's time [ns].
        seq : int
            Its sequence number (step ``k``).

        Returns
        -------
        Records
            No record.
        """
        return Records.join([])

    def segment(self, k: int, travelled: np.ndarray, reference: np.ndarray, ns: int, seq: int) -> Records:
        """Chunk ``k``'s new path points, one Path per path.

        Parameters
        ----------
        k : int
            The chunk's number (0, 1, ...): names the strips in the JSON profile.
        travelled, reference : numpy.ndarray
            The new path points, world ``x, y, z`` [m], shape ``(n, 3)``
            (:meth:`~auvctl.sinks.paths.PathTrace.segment`).
        ns : int
            The message time [ns]: the chunk's last logged sample.
        seq : int
            The sequence number: that sample's step ``k``.

        Returns
        -------
        Records
            ``/auv/path/travelled`` and ``/auv/path/reference`` messages.
        """
        return Records.join(
            [
                Records.single(self.ch["/auv/path/travelled"], ns, seq, self._path(ns, travelled)),
                Records.single(self.ch["/auv/path/reference"], ns, seq, self._path(ns, reference)),
            ]
        )

    def whole(self, travelled: np.ndarray, reference: np.ndarray, ns: int, seq: int) -> Records:
        """The whole paths, stamped ``ns`` (the first sample's time).

        Parameters
        ----------
        travelled, reference : numpy.ndarray
            The whole paths, world ``x, y, z`` [m], shape ``(n, 3)``
            (:meth:`~auvctl.sinks.paths.PathTrace.whole`).
        ns : int
            The message time [ns]: the first logged sample's, so a seek to any time shows them.
        seq : int
            The sequence number: the first logged sample's step.

        Returns
        -------
        Records
            ``/auv/path/travelled_whole`` and ``/auv/path/reference_whole`` messages.
        """
        return Records.join(
            [
                Records.single(self.ch["/auv/path/travelled_whole"], ns, seq, self._path(ns, travelled)),
                Records.single(self.ch["/auv/path/reference_whole"], ns, seq, self._path(ns, reference)),
            ]
        )
