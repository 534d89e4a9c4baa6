"""JSON messages by whole columns: orjson formats every number of a chunk at once, numpy places them.

A :class:`Template` is a message's JSON text with a slot (``\\x00``) for each number and the
name of the column that fills it. :class:`JsonEncoder` compiles the templates of the topics
written per sample into one pattern of segments (literal, number, literal, ...);
:meth:`JsonEncoder.encode` formats the chunk's float columns and integer columns with two
``orjson.dumps`` calls (``OPT_SERIALIZE_NUMPY``) and has :mod:`auvctl.sinks.mcap.assemble`
copy headers, literals and numbers into the chunk's message records. orjson writes the shortest text
that reads back to the same double (``0.1``, ``1e+16``), and ``null`` for NaN and infinities,
so payloads are exact, strict JSON and deterministic.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import orjson

from auvctl.sinks.mcap.writer import Records

SLOT = "\x00"


@dataclass(frozen=True)
class Template:
    """A JSON message's text with a slot (``SLOT``) per number, and the columns filling them.

    Attributes
    ----------
    text : str
        The message's JSON text with ``SLOT`` (``"\\x00"``) where each number goes.
    columns : tuple of str
        The column (:mod:`auvctl.sinks.columns` name) filling each slot, in text order.

    Raises
    ------
    ValueError
        The count of slots in ``text`` differs from the count of ``columns``.
    """

    text: str
    columns: tuple[str, ...]

    def __post_init__(self):
        if self.text.count(SLOT) != len(self.columns):
            raise ValueError(f"template has {self.text.count(SLOT)} slots for {len(self.columns)} columns")


class JsonEncoder:
    """The per-sample JSON messages of several topics, interleaved sample by sample.

    Parameters
    ----------
    topics : list of (channel id, Template)
        In the order their messages follow each other within a sample.
    int_columns : set of str
        The columns written as integers (the others are float64).
    """

    def __init__(self, topics: list[tuple[int, Template]], int_columns: frozenset[str] = frozenset()):
        self.channels = np.array([ch for ch, _ in topics], dtype=np.int64)
        floats: list[str] = []
        ints: list[str] = []
        for _, tpl in topics:
            for c in tpl.columns:
                target = ints if c in int_columns else floats
                if c not in target:
                    target.append(c)
        self.float_columns, self.int_columns = tuple(floats), tuple(ints)
        literals = bytearray()
        # per segment of one sample: (kind, a, b): literal (0, offset, length), float slot (1, col, 0),
        # int slot (2, col, 0); and the message (topic index) it belongs to
        kind, a, b, msg = [], [], [], []
        for t, (_, tpl) in enumerate(topics):
            parts = tpl.text.split(SLOT)
            for i, lit in enumerate(parts):
                raw = lit.encode()
                kind.append(0)
                a.append(len(literals))
                b.append(len(raw))
                msg.append(t)
                literals += raw
                if i < len(tpl.columns):
                    col = tpl.columns[i]
                    is_int = col in int_columns
                    kind.append(2 if is_int else 1)
                    a.append((ints if is_int else floats).index(col))
                    b.append(0)
                    msg.append(t)
        self._literals = np.frombuffer(bytes(literals) or b" ", dtype=np.uint8)
        self._kind = np.array(kind, dtype=np.int64)
        self._a, self._b = np.array(a, dtype=np.int64), np.array(b, dtype=np.int64)
        msg_of = np.array(msg, dtype=np.int64)
        self._first = np.searchsorted(msg_of, np.arange(len(topics) + 1)).astype(np.int64)
        self.per_sample = len(topics)

    def encode(self, columns: dict[str, np.ndarray], log_time: np.ndarray, sequence: np.ndarray) -> Records:
        """The message records of ``m`` samples: ``columns`` maps every column name to an (m,) array.

        Parameters
        ----------
        columns : dict of str to numpy.ndarray
            Column name -> values of shape ``(m,)``; must hold every column of the templates.
        log_time : numpy.ndarray
            int of shape ``(m,)``: each sample's log (and publish) time [ns].
        sequence : numpy.ndarray
            int of shape ``(m,)``: each sample's message sequence number.

        Returns
        -------
        Records
            ``m * per_sample`` message records, sample by sample, each sample's messages in
            the order of ``topics``.

        Raises
        ------
        KeyError
            A template's column missing from ``columns``.
        """
        from auvctl.sinks.mcap import assemble

        m = int(log_time.shape[0])
        texts, starts, lens = [], [], []
        for names, dtype in ((self.float_columns, np.float64), (self.int_columns, np.int64)):
            k = max(1, len(names))
            values = np.zeros((m, k), dtype=dtype)
            for j, name in enumerate(names):
                values[:, j] = columns[name]
            text = orjson.dumps(values, option=orjson.OPT_SERIALIZE_NUMPY)
            buf, st, ln = assemble.number_tokens(text, m, k)
            texts.append(buf)
            starts.append(st)
            lens.append(ln)
        T = self.per_sample
        literal_total = int(self._b[self._kind == 0].sum())
        total = m * (T * assemble.HEADER_BYTES + literal_total)
        for kind, ln in ((1, lens[0]), (2, lens[1])):
            used = self._a[self._kind == kind]
            if used.size:
                total += int(ln[:, used].sum())
        out = np.empty(total, dtype=np.uint8)
        offsets = np.empty(m * T, dtype=np.int64)
        log_time = np.ascontiguousarray(log_time, dtype=np.int64)
        written = assemble.records(
            self._literals, self._kind, self._a, self._b, self._first, self.channels,
            texts[0], starts[0], lens[0], texts[1], starts[1], lens[1],
            log_time, np.ascontiguousarray(sequence, dtype=np.int64), out, offsets,
        )  # fmt: skip
        if written != total:  # cannot happen: the sizes are computed from the same tokens
            raise RuntimeError(f"assembled {written} bytes, expected {total}")
        return Records(out.tobytes(), np.tile(self.channels, m), np.repeat(log_time, T), offsets)


def key(name: str) -> str:
    """A JSON object key (quoted and escaped).

    Parameters
    ----------
    name : str
        The key's text (converted with ``str``).

    Returns
    -------
    str
        ``name`` as a JSON string literal, quotes included, e.g. ``'"eta.x"'``.
    """
    return orjson.dumps(str(name)).decode()


def compact(obj) -> bytes:
    """Compact JSON of a Python object (no NaN: callers write finite values or None).

    Parameters
    ----------
    obj : object
        A JSON-serialisable value (dicts, lists, strings, numbers, None).

    Returns
    -------
    bytes
        UTF-8 JSON without whitespace (orjson: NaN and infinities become ``null``).
    """
    return orjson.dumps(obj)
