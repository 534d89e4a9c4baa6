"""Compiled byte assembly of a chunk's JSON message records (numba, cached like the simulation's code).

orjson formats every number of a chunk in two calls; what is left is copying bytes: each
message record is its 31-byte header, then its template's literal pieces with the numbers'
text between them. Done in numpy this needs an index per output byte (eight times the bytes
moved); these two loops move each byte once. The run has numba loaded already (the simulation
is compiled), so this costs no start-up in a run.
"""

from __future__ import annotations

import numpy as np

from auvctl.jit import entry, njit

COMMA, OPEN, CLOSE = 44, 91, 93  # ',', '[', ']': the only delimiters in orjson's 2-D number arrays
MESSAGE_OPCODE = 0x05
HEADER_BYTES = 31


@entry
def tokens(text, starts, lens):  # pragma: no cover - compiled
    """Start and length of each number in orjson's text of a 2-D array (row-major); returns the count.

    A number is a run of bytes between the delimiters ``,``, ``[`` and ``]`` (``null`` included).

    Parameters
    ----------
    text : numpy.ndarray
        orjson's UTF-8 text of the array, uint8 of shape ``(nbytes,)``.
    starts, lens : numpy.ndarray
        Output, int64 of shape ``(capacity,)``: byte offset into ``text`` and length of each
        number, in row-major order.

    Returns
    -------
    int
        The count of numbers found, or -1 when there are more than ``capacity``.
    """
    n = 0
    inside = False
    for i in range(text.shape[0]):
        c = text[i]
        delim = c in (COMMA, OPEN, CLOSE)
        if inside and delim:
            lens[n] = i - starts[n]
            n += 1
            inside = False
        elif not inside and not delim:
            if n >= starts.shape[0]:
                return -1
            starts[n] = i
            inside = True
    return n


@njit
def _put(out, p, value, nbytes):  # pragma: no cover - compiled
    for k in range(nbytes):
        out[p + k] = (value >> (8 * k)) & 0xFF


@entry
def records(
    lit, kind, a, b, first, channel, ftext, fst, fln, itext, ist, iln, log_time, seq, out, offsets
):  # pragma: no cover - compiled
    """Write the records of ``m`` samples x ``T`` messages into ``out``; their offsets into ``offsets``.

    One sample's messages are the segments ``first[t] .. first[t + 1] - 1`` of the pattern
    (``kind`` 0: ``b[s]`` literal bytes at ``lit[a[s]]``; 1: float column ``a[s]``; 2: integer
    column ``a[s]``). Returns the bytes written.

    Each record is an MCAP Message record: opcode ``0x05``, record length (uint64), channel id
    (uint16), sequence (uint32, ``seq`` modulo 2**32), log time and publish time (uint64 [ns],
    both ``log_time``), all little-endian (the ``HEADER_BYTES`` = 31 header), then the payload.
    Samples are outer, messages inner: record ``i * T + t`` is message ``t`` of sample ``i``.

    Parameters
    ----------
    lit : numpy.ndarray
        The literal pieces of every template, concatenated, uint8.
    kind, a, b : numpy.ndarray
        The pattern's segments, int64 of shape ``(S,)``: the kind (0 literal, 1 float number,
        2 integer number) and its two operands (literal: offset into ``lit`` and length;
        number: column index into the float or integer table, and 0).
    first : numpy.ndarray
        int64 of shape ``(T + 1,)``: message ``t``'s segments are ``first[t] .. first[t + 1] - 1``.
    channel : numpy.ndarray
        int64 of shape ``(T,)``: the MCAP channel id of each message of a sample.
    ftext, itext : numpy.ndarray
        orjson's text (uint8) of the ``(m, kf)`` float table and of the ``(m, ki)`` integer table.
    fst, fln, ist, iln : numpy.ndarray
        int64 of shape ``(m, kf)`` / ``(m, ki)``: start and length of each number in ``ftext`` /
        ``itext`` (from :func:`tokens`).
    log_time : numpy.ndarray
        int64 of shape ``(m,)``: each sample's log time [ns].
    seq : numpy.ndarray
        int64 of shape ``(m,)``: each sample's sequence number (its global sample index).
    out : numpy.ndarray
        Output, uint8, at least the bytes written long (the caller computes the exact size).
    offsets : numpy.ndarray
        Output, int64 of shape ``(m * T,)``: the byte offset of each record in ``out``.

    Returns
    -------
    int
        The bytes written into ``out``.
    """
    m = log_time.shape[0]
    T = channel.shape[0]
    p = 0
    for i in range(m):
        for t in range(T):
            size = 0
            for s in range(first[t], first[t + 1]):
                k = kind[s]
                if k == 0:
                    size += b[s]
                elif k == 1:
                    size += fln[i, a[s]]
                else:
                    size += iln[i, a[s]]
            offsets[i * T + t] = p
            out[p] = MESSAGE_OPCODE
            _put(out, p + 1, size + 22, 8)
            _put(out, p + 9, channel[t], 2)
            _put(out, p + 11, seq[i] & 0xFFFFFFFF, 4)
            _put(out, p + 15, log_time[i], 8)
            _put(out, p + 23, log_time[i], 8)
            p += HEADER_BYTES
            for s in range(first[t], first[t + 1]):
                k = kind[s]
                if k == 0:
                    src, n = a[s], b[s]
                    for j in range(n):
                        out[p + j] = lit[src + j]
                elif k == 1:
                    src, n = fst[i, a[s]], fln[i, a[s]]
                    for j in range(n):
                        out[p + j] = ftext[src + j]
                else:
                    src, n = ist[i, a[s]], iln[i, a[s]]
                    for j in range(n):
                        out[p + j] = itext[src + j]
                p += n
    return p


def number_tokens(text: bytes, m: int, k: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """orjson's text of an (m, k) array as uint8, with each number's start and length (m, k).

    Parameters
    ----------
    text : bytes
        ``orjson.dumps`` of a 2-D numpy array (``OPT_SERIALIZE_NUMPY``).
    m, k : int
        The array's shape: rows (samples) and columns.

    Returns
    -------
    buf : numpy.ndarray
        ``text`` as uint8 (a view of it, not a copy).
    starts, lens : numpy.ndarray
        int64 of shape ``(m, k)``: byte offset in ``buf`` and length of each number's text.

    Raises
    ------
    RuntimeError
        The text does not hold exactly ``m * k`` numbers (not expected from orjson).
    """
    buf = np.frombuffer(text, dtype=np.uint8)
    starts = np.empty(m * k, dtype=np.int64)
    lens = np.empty(m * k, dtype=np.int64)
    n = tokens(buf, starts, lens)
    if n != m * k:  # cannot happen: orjson writes numbers and null between these delimiters
        raise RuntimeError(f"orjson wrote {n} numbers for a {m} x {k} array")
    return buf, starts.reshape(m, k), lens.reshape(m, k)
