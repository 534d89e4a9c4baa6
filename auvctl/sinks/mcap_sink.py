"""MCAP log of a run: JSON messages with jsonschema schemas, readable by Foxglove.

Topics (one message per logged sample unless noted; ``log_time = publish_time =
round(t * 1e9)`` ns of sim time; ``sequence`` = the sample index ``k`` mod 2**32):

==================  ========================  ==================================================
topic               schema                    payload
==================  ========================  ==================================================
``/auv/state``      ``auvctl.State``          ``t, step, x, y, z, psi, u, v, w, r``
``/auv/reference``  ``auvctl.Reference``      ``x, y, z, psi`` (eta_d)
``/auv/error``      ``auvctl.Error``          ``x, y, z, psi`` (eta - eta_d)
``/auv/control``    ``auvctl.Control``        ``commanded / disturbance / applied``, each keyed by
                                              DOF name ``surge, sway, heave, yaw``
``/auv/info``       ``auvctl.Info``           controller diagnostics ``{name: {label: value}}``
                                              (only when the controller has any)
``/tf``             ``foxglove.FrameTransform``  ``world`` -> ``base_link``
``/auv/pose``       ``foxglove.PoseInFrame``  vehicle pose in ``world``
``/scene``          ``foxglove.SceneUpdate``  not per sample: the hull (a cube in ``base_link``,
                                              frame-locked) at the first logged sample, then at the
                                              last logged sample of each block the hull plus the
                                              reference and travelled paths so far (points every
                                              ``SCENE_PATH_SPACING`` s of sim time). Each message is
                                              complete, so Foxglove's seek (latest message) shows
                                              the whole scene.
==================  ========================  ==================================================

Non-finite values (a diverged run) are written as JSON ``null``. Floats are written with
``repr`` (shortest round trip, locale-free), so payloads are deterministic and read back exactly.

Also in the file: a metadata record ``run`` (run_id, scenario_name, controller, dt, actuated,
software versions, info labels, log_every), the resolved scenario as the attachment
``scenario.json``, and at close a metadata record ``status`` (status, message, steps logged).

Speed: messages are not added one at a time. Each block is turned into whole chunks with numpy
(record headers, message indexes) and compressed with zstd; the only per-message Python work is
formatting its JSON text. The file layout (header, schemas, channels, chunks with message indexes,
metadata, attachments, data end, summary with statistics, chunk/attachment/metadata indexes and
summary offsets, footer with summary CRC, chunk CRCs) is the one the ``mcap`` package writes; its
record classes encode everything but the messages.
"""

from __future__ import annotations

import json
import struct
import zlib
from collections import defaultdict
from importlib import resources
from itertools import chain
from pathlib import Path
from typing import IO, TYPE_CHECKING

import numpy as np
from mcap.data_stream import RecordBuilder
from mcap.opcode import Opcode
from mcap.records import (
    Attachment,
    AttachmentIndex,
    Channel,
    Chunk,
    ChunkIndex,
    DataEnd,
    Footer,
    Header,
    Metadata,
    MetadataIndex,
    Schema,
    Statistics,
    SummaryOffset,
)

from auvctl.dofs import DOFS
from auvctl.sinks.base import (
    BODY_FRAME,
    HULL_SIZE,
    SCENE_PATH_SPACING,
    WORLD_FRAME,
    RunMeta,
    check_block,
    decimation,
    info_columns,
    time_ns,
    yaw_quaternion,
)

if TYPE_CHECKING:
    from auvctl.sim.trajectory import Block

MAGIC = b"\x89MCAP0\r\n"
PROFILE = ""  # no ROS profile: plain JSON + jsonschema
TOPICS = ("/auv/state", "/auv/reference", "/auv/error", "/auv/control", "/tf", "/auv/pose")
SCHEMA_OF = {
    "/auv/state": "auvctl.State",
    "/auv/reference": "auvctl.Reference",
    "/auv/error": "auvctl.Error",
    "/auv/control": "auvctl.Control",
    "/auv/info": "auvctl.Info",
    "/tf": "foxglove.FrameTransform",
    "/auv/pose": "foxglove.PoseInFrame",
    "/scene": "foxglove.SceneUpdate",
}
CHUNK_SAMPLES = 2000  # at most this many samples per chunk (~1.5 MB of JSON before zstd)

# Message record header: opcode, record length, channel id, sequence, log time, publish time.
_MSG_HDR = np.dtype([("op", "u1"), ("len", "<u8"), ("ch", "<u2"), ("seq", "<u4"), ("log", "<u8"), ("pub", "<u8")])
assert _MSG_HDR.itemsize == 31


def load_schema(name: str) -> bytes:
    """The bytes of one of our jsonschema files (``auvctl/sinks/schemas/<name>.json``)."""
    return resources.files("auvctl.sinks").joinpath("schemas", f"{name}.json").read_bytes()


# ---------------------------------------------------------------------------------------------
# A minimal MCAP writer that takes whole chunks


class McapFileWriter:
    """Writes an MCAP file whose messages arrive as whole chunks (see :meth:`write_chunk`)."""

    def __init__(self, stream: IO[bytes], compression: str = "zstd", level: int = 1):
        if compression not in ("zstd", "lz4", ""):
            raise ValueError(f"unknown compression {compression!r}")
        self._f = stream
        self._pos = 0
        self._compression = compression
        if compression == "zstd":
            import zstandard

            self._compress = zstandard.ZstdCompressor(level=level).compress
        elif compression == "lz4":
            import lz4.frame

            self._compress = lz4.frame.compress
        else:
            self._compress = bytes
        self.schemas: dict[int, Schema] = {}
        self.channels: dict[int, Channel] = {}
        self._chunk_indexes: list[ChunkIndex] = []
        self._attachment_indexes: list[AttachmentIndex] = []
        self._metadata_indexes: list[MetadataIndex] = []
        self._counts: dict[int, int] = defaultdict(int)
        self._message_count = 0
        self._t_min: int | None = None
        self._t_max = 0
        self.finished = False

    def _write(self, data: bytes) -> None:
        self._f.write(data)
        self._pos += len(data)

    def _record(self, record) -> int:
        """Write one record; returns its offset."""
        b = RecordBuilder()
        record.write(b)
        offset = self._pos
        self._write(b.end())
        return offset

    def start(self, library: str) -> None:
        self._write(MAGIC)
        self._record(Header(profile=PROFILE, library=library))

    def add_schema(self, name: str, data: bytes, encoding: str = "jsonschema") -> int:
        sid = len(self.schemas) + 1
        self.schemas[sid] = Schema(id=sid, name=name, encoding=encoding, data=data)
        self._record(self.schemas[sid])
        return sid

    def add_channel(self, topic: str, schema_id: int, encoding: str = "json") -> int:
        cid = len(self.channels) + 1
        self.channels[cid] = Channel(id=cid, topic=topic, message_encoding=encoding, schema_id=schema_id, metadata={})
        self._record(self.channels[cid])
        return cid

    def add_metadata(self, name: str, data: dict[str, str]) -> None:
        b = RecordBuilder()
        Metadata(name=name, metadata=dict(data)).write(b)
        raw = b.end()
        self._metadata_indexes.append(MetadataIndex(offset=self._pos, length=len(raw), name=name))
        self._write(raw)

    def add_attachment(self, name: str, media_type: str, data: bytes, log_time: int = 0) -> None:
        b = RecordBuilder()
        Attachment(create_time=0, log_time=log_time, name=name, media_type=media_type, data=data).write(b)
        raw = b.end()
        self._attachment_indexes.append(
            AttachmentIndex(
                offset=self._pos,
                length=len(raw),
                log_time=log_time,
                create_time=0,
                data_size=len(data),
                name=name,
                media_type=media_type,
            )
        )
        self._write(raw)

    def write_chunk(
        self, channel_ids: np.ndarray, log_times: np.ndarray, sequences: np.ndarray, payloads: list[bytes]
    ) -> None:
        """Write ``len(payloads)`` messages as one chunk plus its message indexes.

        Messages should be in log-time order. Everything is built in memory first, so an error
        leaves the file as it was.
        """
        m = len(payloads)
        if m == 0:
            return
        channel_ids = np.asarray(channel_ids, dtype=np.uint16)
        log_times = np.asarray(log_times, dtype=np.int64)
        lens = np.fromiter(map(len, payloads), dtype=np.int64, count=m)
        rec_len = lens + _MSG_HDR.itemsize
        starts = np.zeros(m, dtype=np.int64)
        np.cumsum(rec_len[:-1], out=starts[1:])
        total = int(starts[-1] + rec_len[-1])

        hdr = np.empty(m, dtype=_MSG_HDR)
        hdr["op"] = Opcode.MESSAGE
        hdr["len"] = lens + (_MSG_HDR.itemsize - 9)
        hdr["ch"] = channel_ids
        hdr["seq"] = np.asarray(sequences, dtype=np.int64) % (1 << 32)
        hdr["log"] = log_times
        hdr["pub"] = log_times
        hb = hdr.tobytes()
        w = _MSG_HDR.itemsize
        heads = [hb[i : i + w] for i in range(0, m * w, w)]
        data = b"".join(chain.from_iterable(zip(heads, payloads)))
        assert len(data) == total

        t0, t1 = int(log_times.min()), int(log_times.max())
        compressed = self._compress(data)
        b = RecordBuilder()
        Chunk(
            compression=self._compression,
            data=compressed,
            message_start_time=t0,
            message_end_time=t1,
            uncompressed_crc=zlib.crc32(data),
            uncompressed_size=len(data),
        ).write(b)
        chunk_raw = b.end()
        chunk_offset = self._pos

        index_parts = []
        index_offsets: dict[int, int] = {}
        at = chunk_offset + len(chunk_raw)
        counts = {}
        for cid in np.unique(channel_ids).tolist():
            sel = channel_ids == cid
            pairs = np.empty((int(sel.sum()), 2), dtype="<u8")
            pairs[:, 0] = log_times[sel]
            pairs[:, 1] = starts[sel]
            body = pairs.tobytes()
            part = struct.pack("<BQHI", Opcode.MESSAGE_INDEX, 2 + 4 + len(body), cid, len(body)) + body
            index_offsets[cid] = at
            at += len(part)
            index_parts.append(part)
            counts[cid] = len(pairs)
        index_raw = b"".join(index_parts)

        self._write(chunk_raw + index_raw)
        self._chunk_indexes.append(
            ChunkIndex(
                message_start_time=t0,
                message_end_time=t1,
                chunk_start_offset=chunk_offset,
                chunk_length=len(chunk_raw),
                message_index_offsets=index_offsets,
                message_index_length=len(index_raw),
                compression=self._compression,
                compressed_size=len(compressed),
                uncompressed_size=len(data),
            )
        )
        for cid, c in counts.items():
            self._counts[cid] += c
        self._message_count += m
        self._t_min = t0 if self._t_min is None else min(self._t_min, t0)
        self._t_max = max(self._t_max, t1)

    def flush(self) -> None:
        self._f.flush()

    def finish(self) -> None:
        """Write data end, the summary section and the footer."""
        if self.finished:
            return
        self.finished = True
        self._record(DataEnd(data_section_crc=0))
        summary_start = self._pos
        sb = RecordBuilder()
        offsets: list[SummaryOffset] = []

        def group(opcode: int, records) -> None:
            start = sb.count
            for r in records:
                r.write(sb)
            if sb.count > start:
                offsets.append(
                    SummaryOffset(group_opcode=opcode, group_start=summary_start + start, group_length=sb.count - start)
                )

        group(Opcode.SCHEMA, self.schemas.values())
        group(Opcode.CHANNEL, self.channels.values())
        stats = Statistics(
            message_count=self._message_count,
            schema_count=len(self.schemas),
            channel_count=len(self.channels),
            attachment_count=len(self._attachment_indexes),
            metadata_count=len(self._metadata_indexes),
            chunk_count=len(self._chunk_indexes),
            message_start_time=self._t_min or 0,
            message_end_time=self._t_max,
            channel_message_counts={cid: self._counts.get(cid, 0) for cid in self.channels},
        )
        group(Opcode.STATISTICS, [stats])
        group(Opcode.CHUNK_INDEX, self._chunk_indexes)
        group(Opcode.ATTACHMENT_INDEX, self._attachment_indexes)
        group(Opcode.METADATA_INDEX, self._metadata_indexes)
        summary_offset_start = summary_start + sb.count
        for o in offsets:
            o.write(sb)
        summary = sb.end()
        crc = zlib.crc32(summary)
        crc = zlib.crc32(struct.pack("<BQQQ", Opcode.FOOTER, 20, summary_start, summary_offset_start), crc)
        self._write(summary)
        self._record(Footer(summary_start=summary_start, summary_offset_start=summary_offset_start, summary_crc=crc))
        self._write(MAGIC)
        self._f.flush()


# ---------------------------------------------------------------------------------------------
# JSON text


def fmt_column(col: np.ndarray) -> list[str]:
    """JSON number text of each value (``repr``; non-finite -> ``null``)."""
    col = np.asarray(col, dtype=np.float64)
    n = col.shape[0]
    if n == 0:
        return []
    try:
        bits = col.view(np.int64)
    except ValueError:
        bits = np.ascontiguousarray(col).view(np.int64)
    if (bits == bits[0]).all():  # bitwise constant (typically 0.0 on unactuated DOFs)
        v = float(col[0])
        return [repr(v) if np.isfinite(v) else "null"] * n
    out = list(map(float.__repr__, col.tolist()))
    bad = ~np.isfinite(col)
    if bad.any():
        for i in np.flatnonzero(bad).tolist():
            out[i] = "null"
    return out


def _key(name: str) -> str:
    """A JSON object key, escaped for use inside a %-template."""
    return json.dumps(str(name)).replace("%", "%%")


def _compact(obj) -> str:
    return json.dumps(obj, separators=(",", ":"), sort_keys=False, allow_nan=False)


_POS = '"x":%s,"y":%s,"z":%s'
_STATE = '{"t":%s,"step":%s,"x":%s,"y":%s,"z":%s,"psi":%s,"u":%s,"v":%s,"w":%s,"r":%s}'
_POS4 = '{"x":%s,"y":%s,"z":%s,"psi":%s}'
_DOF4 = "{" + ",".join(f'"{d}":%s' for d in DOFS) + "}"
_CONTROL = '{"commanded":' + _DOF4 + ',"disturbance":' + _DOF4 + ',"applied":' + _DOF4 + "}"
_STAMP = '"timestamp":{"sec":%s,"nsec":%s}'
_QUAT = '{"x":0.0,"y":0.0,"z":%s,"w":%s}'
_TF = (
    "{" + _STAMP + f',"parent_frame_id":"{WORLD_FRAME}","child_frame_id":"{BODY_FRAME}",'
    '"translation":{' + _POS + '},"rotation":' + _QUAT + "}"
)
_POSE = "{" + _STAMP + f',"frame_id":"{WORLD_FRAME}","pose":{{"position":{{' + _POS + '},"orientation":' + _QUAT + "}}"
_POINT = "{" + _POS + "}"

_IDENTITY_POSE = {"position": {"x": 0.0, "y": 0.0, "z": 0.0}, "orientation": {"x": 0.0, "y": 0.0, "z": 0.0, "w": 1.0}}


def _entity(stamp: dict, frame: str, eid: str, frame_locked: bool, cubes=(), lines=()) -> dict:
    return {
        "timestamp": stamp,
        "frame_id": frame,
        "id": eid,
        "lifetime": {"sec": 0, "nsec": 0},
        "frame_locked": frame_locked,
        "metadata": [],
        "arrows": [],
        "cubes": list(cubes),
        "spheres": [],
        "cylinders": [],
        "lines": list(lines),
        "triangles": [],
        "texts": [],
        "models": [],
    }


def _hull_entity(stamp: dict) -> dict:
    lx, ly, lz = HULL_SIZE
    cube = {
        "pose": _IDENTITY_POSE,
        "size": {"x": float(lx), "y": float(ly), "z": float(lz)},
        "color": {"r": 1.0, "g": 0.75, "b": 0.1, "a": 0.9},
    }
    return _entity(stamp, BODY_FRAME, "hull", True, cubes=[cube])


def _path_entity(stamp: dict, eid: str, color: dict) -> dict:
    line = {
        "type": 0,
        "pose": _IDENTITY_POSE,
        "thickness": 3.0,
        "scale_invariant": True,
        "points": f"@@{eid}@@",  # replaced by the pre-formatted points
        "color": color,
        "colors": [],
        "indices": [],
    }
    return _entity(stamp, WORLD_FRAME, eid, False, lines=[line])


def _stamp(ns: int) -> dict:
    return {"sec": int(ns // 1_000_000_000), "nsec": int(ns % 1_000_000_000)}


# ---------------------------------------------------------------------------------------------


class McapSink:
    """Streams a run into an MCAP file (see the module docstring for its content)."""

    def __init__(
        self, path: Path, log_every: int = 1, *, compression: str = "zstd", chunk_samples: int = CHUNK_SAMPLES
    ):
        if log_every < 1:
            raise ValueError(f"log_every must be >= 1, got {log_every}")
        self.path = Path(path)
        self.log_every = int(log_every)
        self.compression = compression
        self.chunk_samples = max(1, int(chunk_samples))
        self.meta: RunMeta | None = None
        self.steps_logged = 0
        self._f: IO[bytes] | None = None
        self._w: McapFileWriter | None = None
        self._closed = False
        self._schema_ids: dict[str, int] = {}
        self._ch: dict[str, int] = {}
        self._info_template: str | None = None
        self._info_keys: list[tuple[str, tuple[str, ...]]] = []
        self._path_ref: list[str] = []
        self._path_eta: list[str] = []
        self._path_stride = 1
        self._hull_sent = False
        self._last_ns: int | None = None

    # -- open ----------------------------------------------------------------------------------

    def open(self, meta: RunMeta) -> None:
        if self._w is not None:
            raise RuntimeError("McapSink.open called twice")
        self.meta = meta
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._f = open(self.path, "wb")  # noqa: SIM115 - open across write() calls, closed by close()
        w = self._w = McapFileWriter(self._f, compression=self.compression)
        import mcap

        w.start(library=f"auvctl mcap_sink; mcap-python {getattr(mcap, '__version__', '?')}")
        for topic in (*TOPICS, "/scene"):
            self._channel(topic)
        if meta.info_labels:
            self._set_info_keys({k: tuple(v) for k, v in meta.info_labels.items()})
        self._path_stride = max(1, round(SCENE_PATH_SPACING / meta.dt)) if meta.dt > 0 else 1
        w.add_metadata(
            "run",
            {
                "run_id": str(meta.run_id),
                "scenario_name": str(meta.scenario_name),
                "controller": str(meta.controller),
                "dt": repr(float(meta.dt)),
                "actuated": _compact(list(meta.actuated)),
                "software": _compact(dict(meta.software)),
                "info_labels": _compact({k: list(v) for k, v in meta.info_labels.items()}),
                "log_every": str(self.log_every),
                "axes": "world x, y, z right-handed, z up (z = -10 is 10 m deep); psi about +z",
                **{f"version.{k}": str(v) for k, v in meta.software.items()},
            },
        )
        scenario = json.dumps(meta.scenario, indent=2, sort_keys=True, allow_nan=True, default=str).encode()
        w.add_attachment("scenario.json", "application/json", scenario)
        w.flush()

    def _channel(self, topic: str) -> int:
        assert self._w is not None
        schema = SCHEMA_OF[topic]
        if schema not in self._schema_ids:
            data = load_schema(schema)
            if schema == "auvctl.Info" and self.meta is not None:
                data = self._info_schema(data)
            self._schema_ids[schema] = self._w.add_schema(schema, data)
        self._ch[topic] = self._w.add_channel(topic, self._schema_ids[schema])
        return self._ch[topic]

    def _info_schema(self, base: bytes) -> bytes:
        d = json.loads(base)
        for name, labels in self._info_keys:
            d["properties"][name] = {
                "type": "object",
                "properties": {lab: {"type": ["number", "null"]} for lab in labels},
            }
        return (json.dumps(d, indent=2) + "\n").encode()

    def _set_info_keys(self, labels: dict[str, tuple[str, ...]]) -> None:
        self._info_keys = [(str(k), tuple(str(x) for x in v)) for k, v in labels.items()]
        parts = []
        for name, labs in self._info_keys:
            parts.append(_key(name) + ":{" + ",".join(_key(lab) + ":%s" for lab in labs) + "}")
        self._info_template = "{" + ",".join(parts) + "}"
        if "/auv/info" not in self._ch:
            self._channel("/auv/info")

    # -- write ---------------------------------------------------------------------------------

    def write(self, block: Block) -> None:
        if self._w is None or self.meta is None:
            raise RuntimeError("McapSink.write before open")
        if self._closed:
            raise RuntimeError("McapSink.write after close")
        check_block(block)
        n = len(block)
        if n == 0:
            return
        if block.info and self._info_template is None:
            self._set_info_keys(info_columns(self.meta.info_labels, block.info))
        # scene path points (every SCENE_PATH_SPACING s of sim time, from all samples)
        ps = decimation(block.start, n, self._path_stride)
        self._path_ref.extend(_POINT % r for r in zip(*(fmt_column(block.ref[ps, i]) for i in range(3))))
        self._path_eta.extend(_POINT % r for r in zip(*(fmt_column(block.eta[ps, i]) for i in range(3))))

        s = decimation(block.start, n, self.log_every)
        idx = np.arange(n)[s]
        if idx.size == 0:
            return
        for a in range(0, idx.size, self.chunk_samples):
            part = idx[a : a + self.chunk_samples]
            self._write_samples(block, part, last=(a + self.chunk_samples >= idx.size))
        self._w.flush()

    def _write_samples(self, block: Block, rows: np.ndarray, last: bool) -> None:
        sl = slice(int(rows[0]), int(rows[-1]) + 1, self.log_every)
        m = rows.size
        t = block.t[sl]
        ns = time_ns(t)
        step = block.start + rows
        T = fmt_column(t)
        STEP = list(map(str, step.tolist()))
        SEC = list(map(str, (ns // 1_000_000_000).tolist()))
        NSEC = list(map(str, (ns % 1_000_000_000).tolist()))
        eta = [fmt_column(block.eta[sl, i]) for i in range(4)]
        nu = [fmt_column(block.nu[sl, i]) for i in range(4)]
        ref = [fmt_column(block.ref[sl, i]) for i in range(4)]
        err = [fmt_column(block.error[sl, i]) for i in range(4)]
        ctl = [fmt_column(a[sl, i]) for a in (block.tau_cmd, block.tau_dist, block.tau) for i in range(4)]
        q = yaw_quaternion(block.eta[sl, 3])
        QZ, QW = fmt_column(q[:, 2]), fmt_column(q[:, 3])
        X, Y, Z = eta[0], eta[1], eta[2]

        topics = [
            [_STATE % r for r in zip(T, STEP, *eta, *nu)],
            [_POS4 % r for r in zip(*ref)],
            [_POS4 % r for r in zip(*err)],
            [_CONTROL % r for r in zip(*ctl)],
            [_TF % r for r in zip(SEC, NSEC, X, Y, Z, QZ, QW)],
            [_POSE % r for r in zip(SEC, NSEC, X, Y, Z, QZ, QW)],
        ]
        chans = [self._ch[tp] for tp in TOPICS]
        if self._info_template is not None:
            cols = []
            for name, labs in self._info_keys:
                arr = block.info.get(name)
                if arr is None:
                    cols.extend([["null"] * m] * len(labs))
                    continue
                arr = np.asarray(arr, dtype=np.float64).reshape(len(block), -1)
                for j in range(len(labs)):
                    cols.append(fmt_column(arr[sl, j]) if j < arr.shape[1] else ["null"] * m)
            tmpl = self._info_template
            topics.append([tmpl % r for r in zip(*cols)] if cols else [tmpl] * m)
            chans.append(self._ch["/auv/info"])
        k = len(topics)

        payloads = [p.encode() for p in chain.from_iterable(zip(*topics))]
        ch_ids = np.tile(np.asarray(chans, dtype=np.uint16), m)
        times = np.repeat(ns, k)
        seqs = np.repeat(step, k)
        sid = self._ch["/scene"]
        if not self._hull_sent:
            stamp = _stamp(int(ns[0]))
            payloads.insert(0, _compact({"deletions": [], "entities": [_hull_entity(stamp)]}).encode())
            ch_ids = np.concatenate([[sid], ch_ids])
            times = np.concatenate([[ns[0]], times])
            seqs = np.concatenate([[step[0]], seqs])
            self._hull_sent = True
        if last:
            payloads.append(self._scene(int(ns[-1])).encode())
            ch_ids = np.concatenate([ch_ids, [sid]])
            times = np.concatenate([times, [ns[-1]]])
            seqs = np.concatenate([seqs, [step[-1]]])
        assert self._w is not None
        self._w.write_chunk(ch_ids, times, seqs, payloads)
        self.steps_logged += m
        self._last_ns = int(ns[-1])

    def _scene(self, ns: int) -> str:
        stamp = _stamp(ns)
        ref = _path_entity(stamp, "reference_path", {"r": 0.6, "g": 0.6, "b": 0.6, "a": 1.0})
        eta = _path_entity(stamp, "travelled_path", {"r": 0.1, "g": 0.5, "b": 1.0, "a": 1.0})
        text = _compact({"deletions": [], "entities": [_hull_entity(stamp), ref, eta]})
        text = text.replace('"@@reference_path@@"', "[" + ",".join(self._path_ref) + "]")
        return text.replace('"@@travelled_path@@"', "[" + ",".join(self._path_eta) + "]")

    # -- close ---------------------------------------------------------------------------------

    def close(self, status: str, message: str = "") -> None:
        """Finish the file (status metadata, summary, footer). Idempotent; never leaves it open."""
        if self._closed:
            return
        self._closed = True
        w, f = self._w, self._f
        if w is None or f is None:
            return
        try:
            if not w.finished:
                w.add_metadata(
                    "status",
                    {
                        "status": str(status),
                        "message": str(message),
                        "steps_logged": str(self.steps_logged),
                        "last_log_time_ns": "" if self._last_ns is None else str(self._last_ns),
                    },
                )
                w.finish()
        finally:
            f.close()
