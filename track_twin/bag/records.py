"""Low-level MCAP parsing that survives damage: every length is checked against the bytes that
exist, every chunk is CRC-checked, every loop moves forward, so a truncated or corrupted file
yields what is intact plus a list of :class:`Problem` (never a hang, never an index error).

Only what the bag layer needs is parsed: header, schema, channel, message, chunk, message index,
chunk index, statistics, metadata, data end, footer. After a damaged record the scan resynchronises
on the next chunk record (found by its ``zstd``/``lz4`` compression field and a consistent length)
or, for finalised files, on the chunk offsets of the summary's chunk index.
"""

from __future__ import annotations

import struct
import zlib
from collections.abc import Iterator
from dataclasses import dataclass, field
from mmap import mmap

Buffer = bytes | mmap
MAGIC = b"\x89MCAP0\r\n"
OP_HEADER, OP_FOOTER, OP_SCHEMA, OP_CHANNEL, OP_MESSAGE, OP_CHUNK, OP_MESSAGE_INDEX = 1, 2, 3, 4, 5, 6, 7
OP_CHUNK_INDEX, OP_ATTACHMENT, OP_ATTACHMENT_INDEX, OP_STATISTICS, OP_METADATA = 8, 9, 10, 11, 12
OP_METADATA_INDEX, OP_SUMMARY_OFFSET, OP_DATA_END = 13, 14, 15
FOOTER_SIZE = 1 + 8 + 20  # opcode, length, summary_start, summary_offset_start, summary_crc
MAX_CHUNK_BYTES = 1 << 28  # refuse to inflate a chunk to more than 256 MiB (a damaged size field)

_U16 = struct.Struct("<H")
_U32 = struct.Struct("<I")
_U64 = struct.Struct("<Q")
_REC = struct.Struct("<BQ")
_MSG = struct.Struct("<HIQQ")
_CHUNK_HEAD = struct.Struct("<QQQI")
_STATS = struct.Struct("<QHIIIIQQ")
_RESYNC = (b"\x04\x00\x00\x00zstd", b"\x03\x00\x00\x00lz4")
_CHUNK_FIELD_OFFSET = 1 + 8 + _CHUNK_HEAD.size  # compression string starts here in a chunk record


class Damaged(Exception):
    """A record does not parse (internal; turned into a Problem)."""


@dataclass(frozen=True)
class Problem:
    """Something wrong in a file: ``kind`` is ``truncated``, ``corrupt`` or ``unfinished``."""

    kind: str
    offset: int
    message: str


@dataclass(frozen=True)
class Schema:
    id: int
    name: str
    encoding: str
    data: bytes


@dataclass(frozen=True)
class Channel:
    id: int
    schema_id: int
    topic: str
    message_encoding: str
    metadata: dict[str, str]


@dataclass
class ChunkRef:
    """Where a chunk record is and what its header says; ``counts`` from its message indexes."""

    offset: int
    length: int
    start_time: int
    end_time: int
    uncompressed_size: int
    crc: int
    compression: str
    data_offset: int
    compressed_size: int
    counts: dict[int, int] | None = None


@dataclass(frozen=True)
class Statistics:
    message_count: int
    schema_count: int
    channel_count: int
    chunk_count: int
    start_time: int
    end_time: int
    channel_counts: dict[int, int]


@dataclass
class Layout:
    """Everything the scan found in one file (offsets are file offsets)."""

    size: int
    profile: str = ""
    library: str = ""
    schemas: dict[int, Schema] = field(default_factory=dict)
    channels: dict[int, Channel] = field(default_factory=dict)
    items: list[ChunkRef | int] = field(default_factory=list)  # chunks and loose message offsets, file order
    metadata: dict[str, dict[str, str]] = field(default_factory=dict)
    statistics: Statistics | None = None
    footer_ok: bool = False
    summary_ok: bool = False
    problems: list[Problem] = field(default_factory=list)

    @property
    def chunks(self) -> list[ChunkRef]:
        return [i for i in self.items if isinstance(i, ChunkRef)]

    @property
    def finalised(self) -> bool:
        """Footer and a summary with CRC and statistics intact: a writer closed this file."""
        return self.footer_ok and self.summary_ok and self.statistics is not None


class _Cur:
    """A bounds-checked cursor over ``buf[pos:end]``."""

    __slots__ = ("buf", "end", "pos")

    def __init__(self, buf: memoryview | bytes, pos: int, end: int) -> None:
        self.buf, self.pos, self.end = buf, pos, end

    def take(self, n: int) -> int:
        p = self.pos
        if n < 0 or p + n > self.end:
            raise Damaged(f"field of {n} bytes at offset {p} runs past its record")
        self.pos = p + n
        return p

    def u16(self) -> int:
        return _U16.unpack_from(self.buf, self.take(2))[0]

    def u32(self) -> int:
        return _U32.unpack_from(self.buf, self.take(4))[0]

    def u64(self) -> int:
        return _U64.unpack_from(self.buf, self.take(8))[0]

    def raw(self, n: int) -> bytes:
        p = self.take(n)
        return bytes(self.buf[p:p + n])

    def string(self) -> str:
        try:
            return self.raw(self.u32()).decode("utf-8")
        except UnicodeDecodeError as e:
            raise Damaged(f"string is not UTF-8 ({e.reason})") from None

    def str_map(self) -> dict[str, str]:
        n = self.u32()
        sub = _Cur(self.buf, self.take(n), self.pos)
        out = {}
        while sub.pos < sub.end:
            k = sub.string()
            out[k] = sub.string()
        return out


def parse_schema(c: _Cur) -> Schema:
    sid = c.u16()
    name, encoding = c.string(), c.string()
    return Schema(sid, name, encoding, c.raw(c.u32()))


def parse_channel(c: _Cur) -> Channel:
    cid, sid = c.u16(), c.u16()
    topic, enc = c.string(), c.string()
    return Channel(cid, sid, topic, enc, c.str_map())


def _parse_chunk(buf: memoryview, pos: int, end: int) -> ChunkRef:
    c = _Cur(buf, pos + 9, end)
    start, stop, usize, crc = _CHUNK_HEAD.unpack_from(buf, c.take(_CHUNK_HEAD.size))
    compression = c.string()
    csize = c.u64()
    data = c.take(csize)
    if c.pos != end:
        raise Damaged(f"chunk record length {end - pos - 9} does not match its {csize} bytes of data")
    if compression not in ("", "zstd", "lz4"):
        raise Damaged(f"chunk compression {compression[:20]!r} is unknown")
    return ChunkRef(pos, end - pos, start, stop, usize, crc, compression, data, csize)


def _find_chunk(data: Buffer, buf: memoryview, start: int, limit: int) -> int | None:
    """Offset of the next record at or after ``start`` that parses as a whole chunk, or None."""
    search_from = start + _CHUNK_FIELD_OFFSET
    while search_from < limit:
        hits = [h for sig in _RESYNC if (h := data.find(sig, search_from, limit)) >= 0]
        if not hits:
            return None
        hit = min(hits)
        cand = hit - _CHUNK_FIELD_OFFSET
        if buf[cand] == OP_CHUNK:
            length = _U64.unpack_from(buf, cand + 1)[0]
            if cand + 9 + length <= limit:
                try:
                    _parse_chunk(buf, cand, cand + 9 + length)
                    return cand
                except Damaged:
                    pass
        search_from = hit + 1
    return None


def _index_counts(c: _Cur) -> tuple[int, int]:
    cid = c.u16()
    n = c.u32()
    if n % 16:
        raise Damaged("message index length is not a multiple of 16")
    c.take(n)
    return cid, n // 16


def _read_footer(buf: memoryview, size: int) -> tuple[int, int, int] | None:
    if size < 8 + FOOTER_SIZE + 8 or bytes(buf[size - 8:]) != MAGIC:
        return None
    f = size - 8 - FOOTER_SIZE
    op, length = _REC.unpack_from(buf, f)
    if op != OP_FOOTER or length != 20:
        return None
    s_start, s_off = _U64.unpack_from(buf, f + 9)[0], _U64.unpack_from(buf, f + 17)[0]
    return s_start, s_off, _U32.unpack_from(buf, f + 25)[0]


def scan(data: Buffer) -> Layout:
    """Scan one MCAP file held in ``data`` (bytes or an mmap). Raises ValueError("not mcap: ...")
    if it is not MCAP at all."""
    buf = memoryview(data)
    size = len(buf)
    lay = Layout(size=size)
    head = bytes(buf[:8])
    if size == 0:
        raise ValueError("not mcap: the file is empty")
    if size < 8 and MAGIC.startswith(head):
        lay.problems.append(Problem("truncated", 0, f"file is {size} bytes: it ends inside the MCAP magic"))
        return lay
    if head != MAGIC:
        same = sum(a == b for a, b in zip(head, MAGIC))
        if same >= 5 and size > 9 and buf[8] == OP_HEADER:
            lay.problems.append(Problem("corrupt", 0, f"file magic damaged ({head.hex()})"))
        else:
            raise ValueError("not mcap: it does not start with the MCAP magic")

    footer = _read_footer(buf, size)
    footer_at = size - 8 - FOOTER_SIZE
    limit = size
    if footer is not None:
        lay.footer_ok = True
        s_start = footer[0]
        limit = s_start if 8 < s_start <= footer_at else footer_at

    pos = 8
    # header record
    try:
        if pos + 9 > limit:
            raise Damaged("file ends before the header record")
        op, length = _REC.unpack_from(buf, pos)
        if op != OP_HEADER or pos + 9 + length > limit:
            raise Damaged(f"no header record at offset {pos}")
        c = _Cur(buf, pos + 9, pos + 9 + length)
        lay.profile, lay.library = c.string(), c.string()
        pos += 9 + length
    except Damaged as e:
        kind = "truncated" if size < 8 + 9 + 8 else "corrupt"
        lay.problems.append(Problem(kind, pos, str(e)))
        nxt = _find_chunk(data, buf, pos, limit)
        if nxt is None:
            return lay
        pos = nxt

    last_chunk: ChunkRef | None = None
    data_end_seen = False
    while pos < limit:
        if pos + 9 > limit:
            lay.problems.append(Problem("truncated", pos, f"file ends inside a record header at offset {pos}"))
            break
        op, length = _REC.unpack_from(buf, pos)
        end = pos + 9 + length
        if op == 0 or (OP_DATA_END < op < 0x80) or end > limit:
            nxt = _find_chunk(data, buf, pos + 1, limit)
            if end > limit and 0 < op <= OP_DATA_END and nxt is None and not lay.footer_ok:
                lay.problems.append(Problem("truncated", pos, f"file ends inside a record (opcode {op}) at "
                                            f"offset {pos}: {length} bytes announced, {limit - pos - 9} present"))
                break
            lay.problems.append(Problem("corrupt", pos, f"invalid record (opcode {op}, length {length}) "
                                        f"at offset {pos}"
                                        + (f"; resumed at the chunk at offset {nxt}" if nxt else "")))
            if nxt is None:
                break
            pos, last_chunk = nxt, None
            continue
        try:
            if op == OP_CHUNK:
                last_chunk = _parse_chunk(buf, pos, end)
                lay.items.append(last_chunk)
            elif op == OP_MESSAGE_INDEX:
                cid, n = _index_counts(_Cur(buf, pos + 9, end))
                if last_chunk is not None:
                    if last_chunk.counts is None:
                        last_chunk.counts = {}
                    last_chunk.counts[cid] = n
            elif op == OP_MESSAGE:
                if length < _MSG.size:
                    raise Damaged(f"message record of {length} bytes")
                lay.items.append(pos)
            elif op == OP_SCHEMA:
                s = parse_schema(_Cur(buf, pos + 9, end))
                lay.schemas.setdefault(s.id, s)
            elif op == OP_CHANNEL:
                ch = parse_channel(_Cur(buf, pos + 9, end))
                lay.channels.setdefault(ch.id, ch)
            elif op == OP_METADATA:
                c = _Cur(buf, pos + 9, end)
                mname = c.string()
                lay.metadata[mname] = c.str_map()
            elif op == OP_DATA_END:
                data_end_seen = True
                pos = end
                break
            elif op == OP_FOOTER:
                break
        except Damaged as e:
            lay.problems.append(Problem("corrupt", pos, f"damaged record (opcode {op}) at offset {pos}: {e}"))
            if op == OP_CHUNK:
                nxt = _find_chunk(data, buf, pos + 1, limit)
                if nxt is None:
                    break
                pos, last_chunk = nxt, None
                continue
        pos = end

    if not lay.footer_ok:
        if not any(p.kind == "truncated" for p in lay.problems):
            what = "ends after the data section" if data_end_seen else "has no summary and no footer"
            lay.problems.append(Problem("unfinished", size, f"the file {what}: the writer did not finish "
                                        "(killed or crashed?)"))
        return lay
    _read_summary(buf, lay, footer, footer_at)
    return lay


def _read_summary(buf: memoryview, lay: Layout, footer: tuple[int, int, int], footer_at: int) -> None:
    s_start, _, s_crc = footer
    if s_start == 0:
        lay.problems.append(Problem("corrupt", footer_at, "footer has no summary (no index, no statistics)"))
        return
    if not 8 < s_start <= footer_at:
        lay.problems.append(Problem("corrupt", footer_at, f"footer points to a summary at {s_start}, outside the file"))
        return
    if s_crc and zlib.crc32(buf[s_start:footer_at + 1 + 8 + 16]) != s_crc:
        lay.problems.append(Problem("corrupt", s_start, "summary section fails its CRC (index ignored)"))
        return
    schemas: dict[int, Schema] = {}
    channels: dict[int, Channel] = {}
    chunk_index: list[ChunkRef] = []
    stats = None
    pos = s_start
    try:
        while pos < footer_at:
            if pos + 9 > footer_at:
                raise Damaged("record header runs into the footer")
            op, length = _REC.unpack_from(buf, pos)
            end = pos + 9 + length
            if end > footer_at:
                raise Damaged(f"record (opcode {op}) runs into the footer")
            c = _Cur(buf, pos + 9, end)
            if op == OP_SCHEMA:
                s = parse_schema(c)
                schemas[s.id] = s
            elif op == OP_CHANNEL:
                ch = parse_channel(c)
                channels[ch.id] = ch
            elif op == OP_STATISTICS:
                v = _STATS.unpack_from(buf, c.take(_STATS.size))
                n = c.u32()
                if n % 10:
                    raise Damaged("statistics channel counts are not a multiple of 10 bytes")
                p0 = c.take(n)
                counts = {_U16.unpack_from(buf, p0 + i)[0]: _U64.unpack_from(buf, p0 + i + 2)[0]
                          for i in range(0, n, 10)}
                stats = Statistics(v[0], v[1], v[2], v[5], v[6], v[7], counts)
            elif op == OP_CHUNK_INDEX:
                start, stop, off, clen = (c.u64() for _ in range(4))
                n = c.u32()
                if n % 10:
                    raise Damaged("chunk index offsets are not a multiple of 10 bytes")
                c.take(n)
                c.u64()  # message_index_length
                compression = c.string()
                csize, usize = c.u64(), c.u64()
                chunk_index.append(ChunkRef(off, clen, start, stop, usize, 0, compression, 0, csize))
            pos = end
    except Damaged as e:
        lay.problems.append(Problem("corrupt", pos, f"summary record at offset {pos} damaged: {e} (index ignored)"))
        return
    lay.summary_ok = True
    lay.statistics = stats
    for k, v in schemas.items():
        lay.schemas.setdefault(k, v)
    for k, v in channels.items():
        lay.channels.setdefault(k, v)
    # chunks the linear scan skipped (after a damaged record) but the index knows and that are intact
    known = {i.offset for i in lay.chunks}
    added = False
    for ci in chunk_index:
        if ci.offset in known or ci.offset + ci.length > lay.size or ci.offset < 8:
            continue
        try:
            if buf[ci.offset] != OP_CHUNK or _U64.unpack_from(buf, ci.offset + 1)[0] + 9 != ci.length:
                raise Damaged("not a chunk")
            lay.items.append(_parse_chunk(buf, ci.offset, ci.offset + ci.length))
            added = True
        except Damaged:
            continue
    if added:
        lay.items.sort(key=lambda i: i.offset if isinstance(i, ChunkRef) else i)


def chunk_records(buf: memoryview, ref: ChunkRef) -> memoryview:
    """The decompressed, CRC-checked records of a chunk; raises Damaged."""
    if ref.uncompressed_size > MAX_CHUNK_BYTES:
        raise Damaged(f"chunk claims {ref.uncompressed_size} uncompressed bytes")
    data = buf[ref.data_offset:ref.data_offset + ref.compressed_size]
    if ref.compression == "zstd":
        import zstandard

        try:
            raw = zstandard.ZstdDecompressor().decompress(data, max_output_size=max(ref.uncompressed_size, 1))
        except zstandard.ZstdError as e:
            raise Damaged(f"zstd cannot decompress it ({e})") from None
    elif ref.compression == "lz4":
        try:
            import lz4.frame  # type: ignore[import-not-found]
        except ImportError:
            raise Damaged("lz4 chunk but the lz4 package is not installed") from None
        try:
            raw = lz4.frame.decompress(bytes(data))
        except RuntimeError as e:
            raise Damaged(f"lz4 cannot decompress it ({e})") from None
    else:
        raw = bytes(data)
    if len(raw) != ref.uncompressed_size:
        raise Damaged(f"chunk inflates to {len(raw)} bytes, its header says {ref.uncompressed_size}")
    if ref.crc and zlib.crc32(raw) != ref.crc:
        raise Damaged("chunk fails its CRC")
    return memoryview(raw)


@dataclass(frozen=True)
class RawMessage:
    channel_id: int
    sequence: int
    log_time: int
    publish_time: int
    data: bytes


def iter_chunk(records: memoryview, schemas: dict[int, Schema], channels: dict[int, Channel]
               ) -> Iterator[RawMessage]:
    """Messages of a decompressed chunk, registering the schemas and channels it defines.

    Raises Damaged at the first record that does not parse (messages before it were yielded).
    """
    pos, n = 0, len(records)
    unpack_rec, unpack_msg = _REC.unpack_from, _MSG.unpack_from
    while pos < n:
        if pos + 9 > n:
            raise Damaged(f"record header cut at byte {pos} of the chunk")
        op, length = unpack_rec(records, pos)
        end = pos + 9 + length
        if end > n:
            raise Damaged(f"record (opcode {op}) at byte {pos} of the chunk runs past it")
        if op == OP_MESSAGE:
            if length < 22:
                raise Damaged(f"message record of {length} bytes")
            cid, seq, log, pub = unpack_msg(records, pos + 9)
            yield RawMessage(cid, seq, log, pub, bytes(records[pos + 31:end]))
        elif op == OP_SCHEMA:
            s = parse_schema(_Cur(records, pos + 9, end))
            schemas.setdefault(s.id, s)
        elif op == OP_CHANNEL:
            ch = parse_channel(_Cur(records, pos + 9, end))
            channels.setdefault(ch.id, ch)
        pos = end


def loose_message(buf: memoryview, pos: int) -> RawMessage:
    """The message record at file offset ``pos`` (outside chunks)."""
    length = _U64.unpack_from(buf, pos + 1)[0]
    cid, seq, log, pub = _MSG.unpack_from(buf, pos + 9)
    return RawMessage(cid, seq, log, pub, bytes(buf[pos + 31:pos + 9 + length]))
