"""Scan a whole MCAP file that may be damaged: every record is bounds-checked, every loop moves
forward, so a truncated or corrupted file yields what is intact plus a list of
:class:`~track_twin.bag.records.Problem` (never a hang, never an index error).

After a damaged record the scan resynchronises on the next chunk record (found by its ``zstd`` /
``lz4`` compression field and a consistent length) and, for finalised files, also takes the
intact chunks that the summary's chunk index knows. The summary is used only if its CRC holds.
"""

from __future__ import annotations

import zlib

from track_twin.bag.records import (
    CHUNK_FIELD_OFFSET,
    FOOTER_SIZE,
    MAGIC,
    MSG_HEAD,
    OP_CHANNEL,
    OP_CHUNK,
    OP_CHUNK_INDEX,
    OP_DATA_END,
    OP_FOOTER,
    OP_HEADER,
    OP_MESSAGE,
    OP_MESSAGE_INDEX,
    OP_METADATA,
    OP_SCHEMA,
    OP_STATISTICS,
    REC_HEAD,
    RESYNC_SIGNATURES,
    STATS,
    U16,
    U32,
    U64,
    Buffer,
    Channel,
    ChunkRef,
    Cursor,
    Damaged,
    Layout,
    Problem,
    Schema,
    Statistics,
    parse_channel,
    parse_chunk,
    parse_schema,
)


def _find_chunk(data: Buffer, buf: memoryview, start: int, limit: int) -> int | None:
    """Offset of the next record at or after ``start`` that parses as a whole chunk, or None."""
    search_from = start + CHUNK_FIELD_OFFSET
    while search_from < limit:
        hits = [h for sig in RESYNC_SIGNATURES if (h := data.find(sig, search_from, limit)) >= 0]
        if not hits:
            return None
        hit = min(hits)
        cand = hit - CHUNK_FIELD_OFFSET
        if buf[cand] == OP_CHUNK:
            length = U64.unpack_from(buf, cand + 1)[0]
            if cand + 9 + length <= limit:
                try:
                    parse_chunk(buf, cand, cand + 9 + length)
                    return cand
                except Damaged:
                    pass
        search_from = hit + 1
    return None


def _index_counts(c: Cursor) -> tuple[int, int]:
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
    op, length = REC_HEAD.unpack_from(buf, f)
    if op != OP_FOOTER or length != 20:
        return None
    s_start, s_off = U64.unpack_from(buf, f + 9)[0], U64.unpack_from(buf, f + 17)[0]
    return s_start, s_off, U32.unpack_from(buf, f + 25)[0]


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
        op, length = REC_HEAD.unpack_from(buf, pos)
        if op != OP_HEADER or pos + 9 + length > limit:
            raise Damaged(f"no header record at offset {pos}")
        c = Cursor(buf, pos + 9, pos + 9 + length)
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
        op, length = REC_HEAD.unpack_from(buf, pos)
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
                last_chunk = parse_chunk(buf, pos, end)
                lay.items.append(last_chunk)
            elif op == OP_MESSAGE_INDEX:
                cid, n = _index_counts(Cursor(buf, pos + 9, end))
                if last_chunk is not None:
                    if last_chunk.counts is None:
                        last_chunk.counts = {}
                    last_chunk.counts[cid] = n
            elif op == OP_MESSAGE:
                if length < MSG_HEAD.size:
                    raise Damaged(f"message record of {length} bytes")
                lay.items.append(pos)
            elif op == OP_SCHEMA:
                s = parse_schema(Cursor(buf, pos + 9, end))
                lay.schemas.setdefault(s.id, s)
            elif op == OP_CHANNEL:
                ch = parse_channel(Cursor(buf, pos + 9, end))
                lay.channels.setdefault(ch.id, ch)
            elif op == OP_METADATA:
                c = Cursor(buf, pos + 9, end)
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
            op, length = REC_HEAD.unpack_from(buf, pos)
            end = pos + 9 + length
            if end > footer_at:
                raise Damaged(f"record (opcode {op}) runs into the footer")
            c = Cursor(buf, pos + 9, end)
            if op == OP_SCHEMA:
                s = parse_schema(c)
                schemas[s.id] = s
            elif op == OP_CHANNEL:
                ch = parse_channel(c)
                channels[ch.id] = ch
            elif op == OP_STATISTICS:
                v = STATS.unpack_from(buf, c.take(STATS.size))
                n = c.u32()
                if n % 10:
                    raise Damaged("statistics channel counts are not a multiple of 10 bytes")
                p0 = c.take(n)
                counts = {U16.unpack_from(buf, p0 + i)[0]: U64.unpack_from(buf, p0 + i + 2)[0]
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
            if buf[ci.offset] != OP_CHUNK or U64.unpack_from(buf, ci.offset + 1)[0] + 9 != ci.length:
                raise Damaged("not a chunk")
            lay.items.append(parse_chunk(buf, ci.offset, ci.offset + ci.length))
            added = True
        except Damaged:
            continue
    if added:
        lay.items.sort(key=lambda i: i.offset if isinstance(i, ChunkRef) else i)
