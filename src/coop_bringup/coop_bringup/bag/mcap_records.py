"""MCAP records: encoding, decoding and a tolerant scanner (MCAP format specification, major version 0).

Every record is ``<opcode u8><content length u64><content>``; integers are little endian, a
``String`` is ``<u32 byte length><utf-8>``, a ``Map`` is ``<u32 byte length><key><value>...``.
The writer (:mod:`.mcap_writer`) builds records with the ``encode_*`` functions; recovery
(:mod:`.recover`) walks a possibly truncated file with :func:`scan_records`, which stops at the
first record that does not fit in the bytes present instead of raising.

Only the records coop writes or must salvage are modelled: Header, Footer, Schema, Channel,
Message, Chunk, Message Index, Chunk Index, Statistics, Metadata, Metadata Index, Summary Offset,
Data End. Attachments are recognised (skipped) by the scanner.
"""

from __future__ import annotations

import struct
import zlib
from dataclasses import dataclass, field
from enum import IntEnum
from typing import Iterator, Mapping

from coop_estimator.errors import CoopError

MAGIC = b"\x89MCAP0\r\n"
"""Leading and trailing magic bytes; ``0x30`` (ASCII ``0``) is the major version."""

_U16 = struct.Struct("<H")
_U32 = struct.Struct("<I")
_U64 = struct.Struct("<Q")
_RECORD_HEAD = struct.Struct("<BQ")
MESSAGE_HEAD = struct.Struct("<BQHIQQ")
"""opcode, content length, channel_id, sequence, log_time, publish_time (then the data)."""
MESSAGE_FIXED = 2 + 4 + 8 + 8
"""Bytes of a Message record's content before its data."""
_CHUNK_FIXED = struct.Struct("<QQQI")
_FOOTER = struct.Struct("<BQQQI")
FOOTER_LENGTH = _FOOTER.size
"""Footer record with opcode and length prefix: 1 + 8 + 8 + 8 + 4 = 29 bytes."""


class Op(IntEnum):
    """Record opcodes (MCAP specification, section Records)."""

    HEADER = 0x01
    FOOTER = 0x02
    SCHEMA = 0x03
    CHANNEL = 0x04
    MESSAGE = 0x05
    CHUNK = 0x06
    MESSAGE_INDEX = 0x07
    CHUNK_INDEX = 0x08
    ATTACHMENT = 0x09
    ATTACHMENT_INDEX = 0x0A
    STATISTICS = 0x0B
    METADATA = 0x0C
    METADATA_INDEX = 0x0D
    SUMMARY_OFFSET = 0x0E
    DATA_END = 0x0F


class McapFormatError(CoopError):
    """Bytes that are not a well-formed MCAP record (bad magic, bad lengths, failed CRC)."""


COMPRESSIONS = ("", "zstd", "lz4")
"""Chunk compressions the writer and the scanner support (``""``: none)."""


@dataclass(frozen=True)
class SchemaRecord:
    """Schema (op 0x03): ``id`` > 0, ``name`` e.g. ``std_msgs/msg/Header``, ``encoding`` ``ros2msg``."""

    id: int
    name: str
    encoding: str
    data: bytes


@dataclass(frozen=True)
class ChannelRecord:
    """Channel (op 0x04): one topic; ``metadata`` holds ``offered_qos_profiles`` and ``topic_type_hash``."""

    id: int
    schema_id: int
    topic: str
    message_encoding: str
    metadata: Mapping[str, str] = field(default_factory=dict)


@dataclass(frozen=True)
class MessageRecord:
    """Message (op 0x05): times are uint64 nanoseconds since the Unix epoch."""

    channel_id: int
    sequence: int
    log_time: int
    publish_time: int
    data: bytes


@dataclass(frozen=True)
class ChunkRecord:
    """Chunk (op 0x06) with its ``records`` already decompressed (and CRC-checked if a CRC is set)."""

    message_start_time: int
    message_end_time: int
    uncompressed_size: int
    uncompressed_crc: int
    compression: str
    records: bytes


# ----------------------------------------------------------------------------------- encoding


def encode_string(text: str) -> bytes:
    raw = text.encode("utf-8")
    return _U32.pack(len(raw)) + raw


def encode_map(entries: Mapping[str, str]) -> bytes:
    """``Map<string, string>``; keys are written sorted so equal maps give equal bytes."""
    body = b"".join(encode_string(k) + encode_string(entries[k]) for k in sorted(entries))
    return _U32.pack(len(body)) + body


def encode_record(op: Op, content: bytes) -> bytes:
    return _RECORD_HEAD.pack(op, len(content)) + content


def encode_header(profile: str, library: str) -> bytes:
    return encode_record(Op.HEADER, encode_string(profile) + encode_string(library))


def encode_schema(schema: SchemaRecord) -> bytes:
    data = bytes(schema.data)
    return encode_record(Op.SCHEMA, _U16.pack(schema.id) + encode_string(schema.name)
                         + encode_string(schema.encoding) + _U32.pack(len(data)) + data)


def encode_channel(channel: ChannelRecord) -> bytes:
    return encode_record(Op.CHANNEL, _U16.pack(channel.id) + _U16.pack(channel.schema_id)
                         + encode_string(channel.topic) + encode_string(channel.message_encoding)
                         + encode_map(channel.metadata))


def encode_message(channel_id: int, sequence: int, log_time: int, publish_time: int, data: bytes) -> bytes:
    return MESSAGE_HEAD.pack(Op.MESSAGE, MESSAGE_FIXED + len(data), channel_id, sequence,
                             log_time, publish_time) + data


def encode_chunk(start: int, end: int, uncompressed_size: int, crc: int, compression: str,
                 payload: bytes) -> bytes:
    """Chunk record; ``payload`` is the (already compressed) ``records`` field."""
    return encode_record(Op.CHUNK, _CHUNK_FIXED.pack(start, end, uncompressed_size, crc)
                         + encode_string(compression) + _U64.pack(len(payload)) + payload)


def encode_message_index(channel_id: int, pairs: bytes) -> bytes:
    """Message Index; ``pairs`` is the little-endian ``(log_time u64, offset u64)`` array."""
    return encode_record(Op.MESSAGE_INDEX, _U16.pack(channel_id) + _U32.pack(len(pairs)) + pairs)


def encode_chunk_index(start: int, end: int, chunk_offset: int, chunk_length: int,
                       index_offsets: Mapping[int, int], index_length: int, compression: str,
                       compressed_size: int, uncompressed_size: int) -> bytes:
    offsets = b"".join(_U16.pack(cid) + _U64.pack(index_offsets[cid]) for cid in sorted(index_offsets))
    return encode_record(Op.CHUNK_INDEX, struct.pack("<QQQQ", start, end, chunk_offset, chunk_length)
                         + _U32.pack(len(offsets)) + offsets + _U64.pack(index_length)
                         + encode_string(compression) + _U64.pack(compressed_size)
                         + _U64.pack(uncompressed_size))


def encode_statistics(message_count: int, schema_count: int, channel_count: int, metadata_count: int,
                      chunk_count: int, start: int, end: int, channel_counts: Mapping[int, int]) -> bytes:
    counts = b"".join(_U16.pack(cid) + _U64.pack(channel_counts[cid]) for cid in sorted(channel_counts))
    return encode_record(Op.STATISTICS, struct.pack("<QHIIIIQQ", message_count, schema_count, channel_count,
                                                    0, metadata_count, chunk_count, start, end)
                         + _U32.pack(len(counts)) + counts)


def encode_metadata(name: str, entries: Mapping[str, str]) -> bytes:
    return encode_record(Op.METADATA, encode_string(name) + encode_map(entries))


def encode_metadata_index(offset: int, length: int, name: str) -> bytes:
    return encode_record(Op.METADATA_INDEX, _U64.pack(offset) + _U64.pack(length) + encode_string(name))


def encode_summary_offset(group_op: Op, start: int, length: int) -> bytes:
    return encode_record(Op.SUMMARY_OFFSET, struct.pack("<BQQ", group_op, start, length))


def encode_data_end(crc: int) -> bytes:
    return encode_record(Op.DATA_END, _U32.pack(crc))


def footer_prefix(summary_start: int, summary_offset_start: int) -> bytes:
    """Footer bytes covered by the summary CRC (opcode, length, both offsets)."""
    return _FOOTER.pack(Op.FOOTER, 20, summary_start, summary_offset_start, 0)[:-4]


def encode_footer(summary_start: int, summary_offset_start: int, summary_crc: int) -> bytes:
    return _FOOTER.pack(Op.FOOTER, 20, summary_start, summary_offset_start, summary_crc)


def compress(compression: str, data: bytes) -> bytes:
    """Compress chunk records with ``compression`` (one of :data:`COMPRESSIONS`)."""
    if compression == "":
        return data
    if compression == "zstd":
        import zstandard

        return zstandard.ZstdCompressor(level=1).compress(data)
    if compression == "lz4":
        import lz4.frame

        return lz4.frame.compress(data)
    raise McapFormatError(f"chunk compression {compression!r}: expected one of {COMPRESSIONS}")


def decompress(compression: str, data: bytes, size: int) -> bytes:
    """Inverse of :func:`compress`; ``size`` is the expected uncompressed length."""
    try:
        if compression == "":
            out = bytes(data)
        elif compression == "zstd":
            import zstandard

            out = zstandard.ZstdDecompressor().decompress(bytes(data), max_output_size=size)
        elif compression == "lz4":
            import lz4.frame

            out = lz4.frame.decompress(bytes(data))
        else:
            raise McapFormatError(f"chunk compression {compression!r}: expected one of {COMPRESSIONS}")
    except McapFormatError:
        raise
    except Exception as exc:  # the codecs raise their own error types
        raise McapFormatError(f"chunk does not decompress with {compression!r}: {exc}") from exc
    if len(out) != size:
        raise McapFormatError(f"chunk decompressed to {len(out)} bytes, header says {size}")
    return out


# ----------------------------------------------------------------------------------- decoding


class _Cursor:
    """Reads fields from one record's content; raises McapFormatError past its end."""

    __slots__ = ("buf", "pos", "end")

    def __init__(self, buf: memoryview, pos: int = 0, end: int | None = None) -> None:
        self.buf = buf
        self.pos = pos
        self.end = len(buf) if end is None else end

    def take(self, n: int) -> memoryview:
        if n < 0 or self.pos + n > self.end:
            raise McapFormatError(f"record field of {n} bytes runs past the record end")
        out = self.buf[self.pos:self.pos + n]
        self.pos += n
        return out

    def u16(self) -> int:
        return _U16.unpack(self.take(2))[0]

    def u32(self) -> int:
        return _U32.unpack(self.take(4))[0]

    def u64(self) -> int:
        return _U64.unpack(self.take(8))[0]

    def string(self) -> str:
        try:
            return bytes(self.take(self.u32())).decode("utf-8")
        except UnicodeDecodeError as exc:
            raise McapFormatError(f"string field is not UTF-8: {exc}") from exc

    def string_map(self) -> dict[str, str]:
        length = self.u32()
        inner = _Cursor(self.buf, self.pos, self.pos + length)
        if inner.end > self.end:
            raise McapFormatError("map field runs past the record end")
        out = {}
        while inner.pos < inner.end:
            key = inner.string()
            out[key] = inner.string()
        self.pos = inner.end
        return out


def decode_schema(content: memoryview) -> SchemaRecord:
    c = _Cursor(content)
    sid, name, encoding = c.u16(), c.string(), c.string()
    return SchemaRecord(sid, name, encoding, bytes(c.take(c.u32())))


def decode_channel(content: memoryview) -> ChannelRecord:
    c = _Cursor(content)
    cid, sid = c.u16(), c.u16()
    topic, encoding = c.string(), c.string()
    return ChannelRecord(cid, sid, topic, encoding, c.string_map())


def decode_message(content: memoryview) -> MessageRecord:
    if len(content) < MESSAGE_FIXED:
        raise McapFormatError(f"message record of {len(content)} bytes, expected >= {MESSAGE_FIXED}")
    cid, seq, log_time, pub_time = struct.unpack_from("<HIQQ", content, 0)
    return MessageRecord(cid, seq, log_time, pub_time, bytes(content[MESSAGE_FIXED:]))


def decode_metadata(content: memoryview) -> tuple[str, dict[str, str]]:
    """``(name, entries)`` of a Metadata record (op 0x0C)."""
    c = _Cursor(content)
    name = c.string()
    return name, c.string_map()


def decode_chunk(content: memoryview, *, check_crc: bool = True) -> ChunkRecord:
    """Decode a Chunk and decompress its records; a CRC mismatch raises McapFormatError."""
    c = _Cursor(content)
    start, end, size, crc = _CHUNK_FIXED.unpack(c.take(_CHUNK_FIXED.size))
    compression = c.string()
    records = decompress(compression, c.take(c.u64()), size)
    if check_crc and crc != 0 and zlib.crc32(records) != crc:
        raise McapFormatError(f"chunk CRC {zlib.crc32(records):#010x} != recorded {crc:#010x}")
    return ChunkRecord(start, end, size, crc, compression, records)


@dataclass(frozen=True)
class ScannedRecord:
    """One complete record found by :func:`scan_records`: ``offset`` of its opcode in the buffer."""

    op: int
    offset: int
    content: memoryview

    @property
    def length(self) -> int:
        """Bytes of the whole record, opcode and length prefix included."""
        return 9 + len(self.content)


def scan_records(buf: bytes | memoryview, start: int = 0, end: int | None = None) -> Iterator[ScannedRecord]:
    """Yield the complete records of ``buf[start:end]`` in order; stop silently at a partial one.

    The caller learns where the intact data ends from the last record yielded (``offset + length``).
    """
    view = memoryview(buf)
    stop = len(view) if end is None else end
    pos = start
    while pos + 9 <= stop:
        op, length = _RECORD_HEAD.unpack_from(view, pos)
        if length > stop - pos - 9:
            return
        yield ScannedRecord(op, pos, view[pos + 9:pos + 9 + length])
        pos += 9 + length
