"""How the run talks to its Rerun worker: JSON with numpy arrays carried as raw bytes beside it.

A frame is ``u64 length | u32 header length | header | buffers``: the header is the message as
JSON, each array replaced by ``{"$a": [offset, nbytes, dtype, shape]}`` into the buffers. Only
data crosses (numbers, strings, lists, dicts, arrays of plain dtypes): nothing is executed on
reading (no code is ever loaded from the stream).
"""

from __future__ import annotations

import json
import struct
from typing import IO, Any

import numpy as np

_LEN = struct.Struct("<Q")
_HEAD = struct.Struct("<I")


def encode(obj: Any) -> bytes:
    """One frame holding ``obj``.

    Parameters
    ----------
    obj : object
        Plain data: None, bools, numbers, strings, lists/tuples (sent as lists), dicts (keys
        sent as strings), numpy scalars and arrays of bool, integer or float dtype.

    Returns
    -------
    bytes
        The frame, its length prefix included.

    Raises
    ------
    TypeError
        An array of another dtype (objects, strings, ...), or a value JSON cannot hold.
    """
    buffers: list[bytes] = []
    at = [0]

    def plain(x: Any) -> Any:
        if isinstance(x, np.ndarray):
            a = np.ascontiguousarray(x)
            if a.dtype.kind not in "biuf":
                raise TypeError(f"cannot send an array of dtype {a.dtype}")
            raw = a.tobytes()
            ref = {"$a": [at[0], len(raw), a.dtype.str, list(a.shape)]}
            buffers.append(raw)
            at[0] += len(raw)
            return ref
        if isinstance(x, dict):
            return {str(k): plain(v) for k, v in x.items()}
        if isinstance(x, list | tuple):
            return [plain(v) for v in x]
        if isinstance(x, np.generic):
            return x.item()
        return x

    head = json.dumps(plain(obj), allow_nan=True).encode()
    body = _HEAD.pack(len(head)) + head + b"".join(buffers)
    return _LEN.pack(len(body)) + body


def decode(body: bytes) -> Any:
    """The object of a frame's body (the frame without its length).

    Parameters
    ----------
    body : bytes
        The frame after its u64 length: header length, JSON header, buffers.

    Returns
    -------
    object
        The data sent, tuples as lists, each array a fresh copy (writable).
    """
    (n,) = _HEAD.unpack_from(body)
    data = memoryview(body)[_HEAD.size + n :]

    def back(x: Any) -> Any:
        if isinstance(x, dict):
            if set(x) == {"$a"}:
                offset, nbytes, dtype, shape = x["$a"]
                return np.frombuffer(data[offset : offset + nbytes], dtype=np.dtype(dtype)).reshape(shape).copy()
            return {k: back(v) for k, v in x.items()}
        if isinstance(x, list):
            return [back(v) for v in x]
        return x

    return back(json.loads(bytes(body[_HEAD.size : _HEAD.size + n])))


def send(stream: IO[bytes], obj: Any) -> None:
    """Write one frame.

    Parameters
    ----------
    stream : binary file
        Where to write (a pipe); flushed after the frame.
    obj : object
        The data (see :func:`encode`).
    """
    stream.write(encode(obj))
    stream.flush()


def receive(stream: IO[bytes]) -> Any | None:
    """Read one frame; None at the end of the stream (or a frame cut short).

    Parameters
    ----------
    stream : binary file
        Where to read (a pipe); blocks until a whole frame or the end arrives.

    Returns
    -------
    object or None
        The decoded data (see :func:`decode`).
    """
    head = stream.read(_LEN.size)
    if len(head) < _LEN.size:
        return None
    n = _LEN.unpack(head)[0]
    body = stream.read(n)
    if len(body) < n:
        return None
    return decode(body)
