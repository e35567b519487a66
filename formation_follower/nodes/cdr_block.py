"""Many serialized stamped messages of one type read at once, into one array.

The ``ros`` mode records every publication of the run (N x 240 messages per simulated
second); reading each buffer when it is published costs about 5 us (``StampedReader``).
The buffers of one stream nearly always share their representation, length and frame
ids, so the same fields sit at the same offsets in each: joined into one
``(M, length)`` byte array, every column of a field is one numpy view. The values are
the per-buffer reader's bit for bit (the same float64 bytes; the stamp is
``sec + nanosec * 1e-9`` in float64, as ``StampedReader`` computes it); buffers that do
not share a layout are read one by one.
"""

from __future__ import annotations

import struct
from collections.abc import Callable, Sequence

import numpy as np

from .cdr_layout import REPRESENTATIONS, SIZES, Layout

#: read one buffer: (stamp s, frame_id, values)
Reader = Callable[[object], tuple]


def field_offsets(layout: Layout, lengths: tuple[int, ...], fields: Sequence[int],
                  align8: int = 8) -> list[int]:
    """Byte offsets (from the start of the buffer, encapsulation header included) of
    ``fields`` (indices into ``layout.fields``) for strings of CDR ``lengths``."""
    out = []
    for j in fields:
        fmt = layout.format(lengths, ((j, 1),), align8, tail=False)
        out.append(4 + struct.calcsize("<" + fmt) - SIZES[layout.fields[j]])
    return out


def _lengths(buf, order: str, strings: int) -> tuple[tuple[int, ...], int]:
    """The CDR lengths of the header's frame_id and the ``strings`` after it, and the
    offset where the strings end."""
    u32 = struct.Struct(order + "I")
    (n,) = u32.unpack_from(buf, 12)
    lengths, off = (n,), 16 + n
    for _ in range(strings):
        off += -(off - 4) % 4
        (m,) = u32.unpack_from(buf, off)
        lengths += (m,)
        off += 4 + m
    return lengths, off


def stamped_rows(layout: Layout, first: int, count: int, bufs: Sequence,
                 read: Reader) -> np.ndarray:
    """Stamp and ``count`` float64 fields (from index ``first``) of every buffer.

    Parameters
    ----------
    layout : Layout
        The messages' layout; the fields read must be float64 (``"d"``).
    first, count : int
        The fields: ``layout.fields[first:first + count]``.
    bufs : sequence of bytes-like
        Serialized messages (or message objects), in the order they were recorded.
    read : callable
        The per-message reader of this type (``cdr_read.point_fields`` and friends:
        ``msg -> (stamp, frame_id, values)`` with the selected fields first in
        ``values``), for the buffers that cannot be read as a block.

    Returns
    -------
    numpy.ndarray, shape (M, 1 + count)
        Per buffer: stamp [s], then the fields, in the order of ``bufs``.

    Raises
    ------
    CdrError
        From ``read``, for a buffer that neither way can read.
    """
    if not (first >= 0 and count >= 1 and first + count <= len(layout.fields)):
        raise ValueError(f"{layout.typename}: fields {first}..{first + count - 1} outside "
                         f"0..{len(layout.fields) - 1}")
    if any(c != "d" for c in layout.fields[first:first + count]):
        raise ValueError(f"{layout.typename}: fields {first}..{first + count - 1} are not "
                         "all float64")
    if not len(bufs):
        return np.empty((0, 1 + count))
    block = _block(layout, first, count, bufs)
    if block is not None:
        return block
    rows = np.empty((len(bufs), 1 + count))
    for k, msg in enumerate(bufs):
        stamp, _, values = read(msg)
        rows[k, 0] = stamp
        rows[k, 1:] = values[:count]
    return rows


def _block(layout: Layout, first: int, count: int, bufs: Sequence) -> np.ndarray | None:
    """``stamped_rows`` as one array, or None when the buffers do not share a layout."""
    b0 = bufs[0]
    if not isinstance(b0, (bytes, bytearray)) or len(b0) < 16:
        return None
    size = len(b0)
    try:
        rep = (b0[0] << 8) | b0[1]
        order, align8 = REPRESENTATIONS[rep]
        lengths, end = _lengths(b0, order, layout.strings)
        offsets = field_offsets(layout, lengths, range(first, first + count), align8)
    except (KeyError, struct.error, ValueError):
        return None
    if offsets[-1] + 8 > size or end > size:
        return None
    if any(not isinstance(b, (bytes, bytearray)) or len(b) != size for b in bufs):
        return None
    raw = np.frombuffer(b"".join(bufs), dtype=np.uint8).reshape(len(bufs), size)
    # the representation and the strings (lengths and bytes) the same in every buffer
    same = raw[:, 12:end] == raw[0, 12:end]
    if not (same.all() and (raw[:, :4] == raw[0, :4]).all()):
        return None
    rows = np.empty((len(bufs), 1 + count))
    sec = raw[:, 4:8].copy().view(order + "i4")[:, 0]
    nanosec = raw[:, 8:12].copy().view(order + "u4")[:, 0]
    rows[:, 0] = sec.astype(np.float64) + nanosec.astype(np.float64) * 1e-9
    for k, off in enumerate(offsets):
        rows[:, 1 + k] = raw[:, off:off + 8].copy().view(order + "f8")[:, 0]
    return rows
