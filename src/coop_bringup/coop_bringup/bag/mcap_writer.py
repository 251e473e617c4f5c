"""Chunked, indexed MCAP file writer built for a recorder that can be killed.

Layout written (MCAP specification, "Multiple Messages with Chunk Indices")::

    Magic Header [Schema Channel]* (Chunk MessageIndex*)* [Metadata]* DataEnd
    Schema* Channel* Statistics ChunkIndex* [MetadataIndex*] SummaryOffset* Footer Magic

Schema and Channel records go straight to the file when a topic is added, outside any chunk, so
a file cut anywhere still declares every channel before its first message. Messages accumulate
in an in-memory chunk that is written (one ``write`` call: the Chunk and its Message Index
records, then ``flush``; ``os.fsync`` on request) as soon as it holds ``chunk_size`` bytes or its
first message is ``chunk_interval_s`` old. A SIGKILL therefore loses only the open chunk; the
kernel keeps what was written. :mod:`.recover` turns such a file back into a complete one.

CRCs: chunk CRCs, the data-section CRC (magic included, as the reference writers compute it) and
the summary CRC are all written, so readers that validate them can.
"""

from __future__ import annotations

import os
import sys
import time
import zlib
from array import array
from dataclasses import dataclass
from pathlib import Path
from typing import BinaryIO, Mapping

from coop_estimator.errors import ConfigurationError

from .mcap_records import (
    COMPRESSIONS,
    MAGIC,
    MESSAGE_FIXED,
    MESSAGE_HEAD,
    ChannelRecord,
    Op,
    SchemaRecord,
    compress,
    encode_channel,
    encode_chunk,
    encode_chunk_index,
    encode_data_end,
    encode_footer,
    encode_header,
    encode_message_index,
    encode_metadata,
    encode_metadata_index,
    encode_schema,
    encode_statistics,
    encode_summary_offset,
    footer_prefix,
)

DEFAULT_CHUNK_SIZE = 768 * 1024
"""Uncompressed chunk size that closes a chunk [bytes] (the MCAP C++ writer's default)."""
DEFAULT_CHUNK_INTERVAL_S = 1.0
"""Age of a chunk's first message that closes the chunk [s]: the most a SIGKILL can lose."""
LIBRARY = "coop_bringup.bag"

_MESSAGE = int(Op.MESSAGE)
_LITTLE = sys.byteorder == "little"


@dataclass(frozen=True)
class McapStats:
    """What a closed file holds: counts and the log-time span [ns since epoch] of its messages."""

    message_count: int
    chunk_count: int
    start_time: int
    end_time: int
    channel_message_counts: Mapping[int, int]


class McapWriter:
    """Writes one MCAP file; not thread-safe (one recorder loop owns it).

    Args:
        path: the ``.mcap`` file to create (must not exist).
        profile: MCAP profile of the Header record (``ros2`` for rosbag2 bags).
        chunk_size: uncompressed bytes at which a chunk is closed, in [1 KiB, 512 MiB].
        chunk_interval_s: age [s] at which an open chunk is closed, in [0.001, 3600].
        compression: chunk compression, one of ``"", "zstd", "lz4"``.
        fsync: also ``os.fsync`` after every chunk (survives power loss, costs latency).
    """

    def __init__(self, path: str | Path, *, profile: str = "ros2", chunk_size: int = DEFAULT_CHUNK_SIZE,
                 chunk_interval_s: float = DEFAULT_CHUNK_INTERVAL_S, compression: str = "",
                 fsync: bool = False) -> None:
        if isinstance(chunk_size, bool) or not isinstance(chunk_size, int) or not 1024 <= chunk_size <= 2**29:
            raise ConfigurationError("chunk_size", chunk_size, "an int in [1024, 536870912] bytes")
        if not isinstance(chunk_interval_s, (int, float)) or not 0.001 <= chunk_interval_s <= 3600.0:
            raise ConfigurationError("chunk_interval_s", chunk_interval_s, "a number in [0.001, 3600] s")
        if compression not in COMPRESSIONS:
            raise ConfigurationError("compression", compression, f"one of {COMPRESSIONS}")
        self.path = Path(path)
        self._file: BinaryIO = open(self.path, "xb", buffering=0)
        self._chunk_size = chunk_size
        self._interval_ns = int(chunk_interval_s * 1e9)
        self._compression = compression
        self._fsync = fsync
        self._pos = 0
        self._data_crc = 0
        self._schemas: dict[int, SchemaRecord] = {}
        self._channels: dict[int, ChannelRecord] = {}
        self._chunk_indexes: list[bytes] = []
        self._metadata_indexes: list[bytes] = []
        self._counts: dict[int, int] = {}
        self._start = 2**64 - 1
        self._end = 0
        self._chunk = bytearray()
        self._index: dict[int, array] = {}
        self._chunk_born = 0
        self._closed = False
        self._in_data = True
        self._emit(MAGIC + encode_header(profile, LIBRARY))

    # ------------------------------------------------------------------ topics and messages

    def add_schema(self, schema: SchemaRecord) -> None:
        """Declare a schema (written to the file at once). Its id must be new and > 0."""
        if schema.id <= 0 or schema.id in self._schemas:
            raise ConfigurationError("schema.id", schema.id, f"a new id in [1, 65535], not {sorted(self._schemas)}")
        self._schemas[schema.id] = schema
        self._emit(encode_schema(schema))

    def add_channel(self, channel: ChannelRecord) -> None:
        """Declare a channel (written to the file at once); its schema must be declared."""
        if channel.id in self._channels:
            raise ConfigurationError("channel.id", channel.id, "an id not used by another channel")
        if channel.schema_id not in self._schemas:
            raise ConfigurationError("channel.schema_id", channel.schema_id, f"one of {sorted(self._schemas)}")
        self._channels[channel.id] = channel
        self._counts[channel.id] = 0
        self._emit(encode_channel(channel))

    def write(self, channel_id: int, data: bytes, log_time: int, publish_time: int, sequence: int = 0) -> None:
        """Append one message (CDR bytes) to the open chunk; times in ns since the epoch.

        The hot path of the recorder: no validation beyond what ``struct`` does (a channel that
        was never added raises KeyError at the next chunk close at the latest).
        """
        chunk = self._chunk
        offset = len(chunk)
        if offset == 0:
            self._chunk_born = time.monotonic_ns()
        chunk += MESSAGE_HEAD.pack(_MESSAGE, MESSAGE_FIXED + len(data), channel_id, sequence,
                                   log_time, publish_time)
        chunk += data
        index = self._index.get(channel_id)
        if index is None:
            if channel_id not in self._channels:
                del chunk[offset:]
                raise ConfigurationError("channel_id", channel_id, f"one of {sorted(self._channels)}")
            index = self._index[channel_id] = array("Q")
        index.append(log_time)
        index.append(offset)
        if len(chunk) >= self._chunk_size:
            self.flush()

    def flush_if_due(self, now_ns: int | None = None) -> bool:
        """Close the open chunk if its first message is ``chunk_interval_s`` old; True if it did."""
        if not self._chunk:
            return False
        now = time.monotonic_ns() if now_ns is None else now_ns
        if now - self._chunk_born >= self._interval_ns:
            self.flush()
            return True
        return False

    def flush(self) -> None:
        """Write the open chunk and its message indexes now (no-op when it is empty)."""
        if not self._chunk:
            return
        records = bytes(self._chunk)
        payload = compress(self._compression, records)
        start = min(min(ix[0::2]) for ix in self._index.values())
        end = max(max(ix[0::2]) for ix in self._index.values())
        chunk_record = encode_chunk(start, end, len(records), zlib.crc32(records), self._compression, payload)
        chunk_offset = self._pos
        parts = [chunk_record]
        index_offsets: dict[int, int] = {}
        cursor = chunk_offset + len(chunk_record)
        for cid in sorted(self._index):
            pairs = self._index[cid]
            self._counts[cid] += len(pairs) // 2
            if not _LITTLE:
                pairs.byteswap()
            part = encode_message_index(cid, pairs.tobytes())
            index_offsets[cid] = cursor
            cursor += len(part)
            parts.append(part)
        index_length = cursor - chunk_offset - len(chunk_record)
        self._chunk_indexes.append(encode_chunk_index(start, end, chunk_offset, len(chunk_record), index_offsets,
                                                      index_length, self._compression, len(payload), len(records)))
        self._start = min(self._start, start)
        self._end = max(self._end, end)
        self._chunk.clear()
        self._index.clear()
        self._emit(b"".join(parts))
        if self._fsync:
            os.fsync(self._file.fileno())

    def add_metadata(self, name: str, entries: Mapping[str, str]) -> None:
        """A Metadata record (after the open chunk is flushed), indexed in the summary."""
        self.flush()
        record = encode_metadata(name, dict(entries))
        self._metadata_indexes.append(encode_metadata_index(self._pos, len(record), name))
        self._emit(record)

    # ------------------------------------------------------------------ closing

    @property
    def closed(self) -> bool:
        return self._closed

    def stats(self) -> McapStats:
        """Counts of the messages written so far (the open chunk included)."""
        counts = dict(self._counts)
        start, end = self._start, self._end
        for cid, ix in self._index.items():
            counts[cid] += len(ix) // 2
            start = min(start, min(ix[0::2]))
            end = max(end, max(ix[0::2]))
        total = sum(counts.values())
        return McapStats(total, len(self._chunk_indexes) + (1 if self._chunk else 0),
                         start if total else 0, end if total else 0, counts)

    def close(self) -> McapStats:
        """Flush, write Data End, the summary and the footer; close the file. Idempotent."""
        if self._closed:
            return self.stats()
        self.flush()
        stats = self.stats()
        self._emit(encode_data_end(self._data_crc))
        self._in_data = False
        summary_start = self._pos
        groups: list[tuple[Op, bytes]] = [
            (Op.SCHEMA, b"".join(encode_schema(self._schemas[k]) for k in sorted(self._schemas))),
            (Op.CHANNEL, b"".join(encode_channel(self._channels[k]) for k in sorted(self._channels))),
            (Op.STATISTICS, encode_statistics(stats.message_count, len(self._schemas), len(self._channels),
                                              len(self._metadata_indexes), stats.chunk_count, stats.start_time,
                                              stats.end_time, stats.channel_message_counts)),
            (Op.CHUNK_INDEX, b"".join(self._chunk_indexes)),
            (Op.METADATA_INDEX, b"".join(self._metadata_indexes)),
        ]
        summary = bytearray()
        offsets = bytearray()
        for op, blob in groups:
            if blob:
                offsets += encode_summary_offset(op, summary_start + len(summary), len(blob))
                summary += blob
        summary_offset_start = summary_start + len(summary)
        summary += offsets
        crc = zlib.crc32(footer_prefix(summary_start, summary_offset_start), zlib.crc32(summary))
        self._emit(bytes(summary) + encode_footer(summary_start, summary_offset_start, crc) + MAGIC)
        self._file.close()
        self._closed = True
        return stats

    def abort(self) -> None:
        """Close the file as it is (no summary), e.g. after an error; :mod:`.recover` can fix it."""
        if not self._closed:
            self._file.close()
            self._closed = True

    def _emit(self, data: bytes) -> None:
        view = memoryview(data)
        while view:
            written = self._file.write(view)
            view = view[written:]
        if self._in_data:
            self._data_crc = zlib.crc32(data, self._data_crc)
        self._pos += len(data)
