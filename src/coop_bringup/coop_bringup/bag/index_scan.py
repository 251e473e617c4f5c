"""Read chosen channels of an MCAP file through its chunk and message indexes.

The summary's Chunk Index records say which channels each chunk holds (``message_index_offsets``)
and the Message Index records after each chunk list ``(log_time, offset)`` of every message of a
channel in it. :func:`iter_channel_messages` therefore decompresses only the chunks that hold a
wanted channel and unpacks only the wanted messages, without building a record object for the
others: reading one topic of many costs about what that topic holds, not the whole file.

Order: chunk by chunk in file order, messages in their order inside a chunk (the write order).
For a bag from one writer that is log-time order; callers that need it sorted regardless sort by
the returned log times (:meth:`.reader.BagReader.columns` does).
"""

from __future__ import annotations

import mmap
import struct
from pathlib import Path
from typing import Any, Collection, Iterator

import numpy as np

from .mcap_records import MESSAGE_FIXED, McapFormatError, Op, decode_chunk

_RECORD_HEAD = struct.Struct("<BQ")
_MESSAGE_HEAD = struct.Struct("<BQHIQQ")
_INDEX_HEAD = struct.Struct("<HI")


def has_message_indexes(summary: Any) -> bool:
    """Whether every chunk of a summary (``mcap`` package's ``Summary``) lists message indexes."""
    return bool(summary.chunk_indexes) and all(ci.message_index_offsets for ci in summary.chunk_indexes)


def iter_channel_messages(path: Path, summary: Any, channel_ids: Collection[int], start_ns: int | None = None,
                          end_ns: int | None = None) -> Iterator[tuple[int, int, int, bytes]]:
    """``(channel_id, log_time, publish_time, data)`` of the messages of ``channel_ids`` with
    ``start_ns <= log_time < end_ns``.

    Raises:
        McapFormatError: an index points at something that is not the record it should be.
    """
    wanted = set(channel_ids)
    with open(path, "rb") as f:
        mm = mmap.mmap(f.fileno(), 0, access=mmap.ACCESS_READ)
    try:
        for ci in sorted(summary.chunk_indexes, key=lambda c: c.chunk_start_offset):
            if (start_ns is not None and ci.message_end_time < start_ns) or \
                    (end_ns is not None and ci.message_start_time >= end_ns):
                continue
            cids = [cid for cid in ci.message_index_offsets if cid in wanted]
            if not cids:
                continue
            offsets = np.sort(np.concatenate([_index_offsets(mm, ci.message_index_offsets[c], c) for c in cids]))
            op, length = _RECORD_HEAD.unpack_from(mm, ci.chunk_start_offset)
            if op != Op.CHUNK or 9 + length != ci.chunk_length:
                raise McapFormatError(f"chunk index points at offset {ci.chunk_start_offset}, not at a chunk")
            records = decode_chunk(memoryview(mm[ci.chunk_start_offset + 9:ci.chunk_start_offset + ci.chunk_length])
                                   ).records
            for off in offsets.tolist():
                op, size, cid, _seq, log_time, pub_time = _MESSAGE_HEAD.unpack_from(records, off)
                if op != Op.MESSAGE:
                    raise McapFormatError(f"message index points at a record of opcode {op:#x} in a chunk")
                if (start_ns is not None and log_time < start_ns) or (end_ns is not None and log_time >= end_ns):
                    continue
                begin = off + 9 + MESSAGE_FIXED
                yield cid, log_time, pub_time, records[begin:off + 9 + size]
    finally:
        mm.close()


def _index_offsets(mm: mmap.mmap, offset: int, channel_id: int) -> np.ndarray:
    op, _length = _RECORD_HEAD.unpack_from(mm, offset)
    cid, nbytes = _INDEX_HEAD.unpack_from(mm, offset + 9)
    if op != Op.MESSAGE_INDEX or cid != channel_id:
        raise McapFormatError(f"chunk index points at offset {offset}, not at channel {channel_id}'s message index")
    pairs = np.frombuffer(mm[offset + 15:offset + 15 + nbytes], dtype="<u8").reshape(-1, 2)
    return pairs[:, 1].astype(np.int64)
