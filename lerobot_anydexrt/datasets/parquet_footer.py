"""Rebuild the footer of a Parquet file whose writer was killed: its complete row groups become readable.

LeRobot appends each saved episode to an open `pyarrow.parquet.ParquetWriter` (one row group per
`write_table`); the footer that lists the row groups is written only when the writer closes. After a
SIGKILL or power loss the file holds `PAR1` and every finished row group's pages, but no footer, so no
Parquet reader opens it. The pages carry their own headers, so the row groups can be found again: this
module walks the page headers (Thrift compact protocol, the Parquet format's encoding), groups the pages
into column chunks using the schema (taken from a reference footer of the same Arrow schema, which also
supplies the Arrow and Hugging Face schema metadata) and writes a new footer. A row group cut short by
the kill is left out. The codec is not stored in page headers: the caller names the writer's.
"""

from __future__ import annotations

import io
import struct
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import pyarrow as pa
import pyarrow.parquet as pq

MAGIC = b"PAR1"
CODECS = {"uncompressed": 0, "snappy": 1, "gzip": 2, "brotli": 4, "zstd": 6, "lz4": 7}
# Thrift compact types.
_STOP, _TRUE, _FALSE, _I8, _I16, _I32, _I64, _DOUBLE, _BINARY, _LIST, _SET, _MAP, _STRUCT = range(13)
# Parquet page types (PageHeader.type).
_DATA_PAGE, _INDEX_PAGE, _DICTIONARY_PAGE, _DATA_PAGE_V2 = range(4)


class FooterError(Exception):
    """The file is not a Parquet file this module can repair (the caller turns it into one sentence)."""


# --- Thrift compact protocol: structs as {field id: (type, value)}, lists as (element type, [values]) ------


def _varint(buf: io.BytesIO) -> int:
    shift = result = 0
    while True:
        byte = buf.read(1)
        if not byte:
            raise FooterError("truncated varint")
        result |= (byte[0] & 0x7F) << shift
        if not byte[0] & 0x80:
            return result
        shift += 7


def _zigzag(n: int) -> int:
    return (n >> 1) ^ -(n & 1)


def _read_value(buf: io.BytesIO, kind: int) -> Any:
    if kind in (_TRUE, _FALSE):  # only inside lists: one byte each
        return buf.read(1)[0] == _TRUE
    if kind == _I8:
        return struct.unpack("<b", buf.read(1))[0]
    if kind in (_I16, _I32, _I64):
        return _zigzag(_varint(buf))
    if kind == _DOUBLE:
        return struct.unpack("<d", buf.read(8))[0]
    if kind == _BINARY:
        n = _varint(buf)
        data = buf.read(n)
        if len(data) != n:
            raise FooterError("truncated binary")
        return data
    if kind in (_LIST, _SET):
        head = buf.read(1)
        if not head:
            raise FooterError("truncated list")
        size, elem = head[0] >> 4, head[0] & 0x0F
        if size == 15:
            size = _varint(buf)
        return elem, [_read_value(buf, elem) for _ in range(size)]
    if kind == _MAP:
        size = _varint(buf)
        if size == 0:
            return (0, 0, [])
        types = buf.read(1)[0]
        k, v = types >> 4, types & 0x0F
        return k, v, [(_read_value(buf, k), _read_value(buf, v)) for _ in range(size)]
    if kind == _STRUCT:
        return read_struct(buf)
    raise FooterError(f"unknown thrift type {kind}")


def read_struct(buf: io.BytesIO) -> dict[int, tuple[int, Any]]:
    """One compact-protocol struct from `buf` (advanced past it)."""
    out: dict[int, tuple[int, Any]] = {}
    last = 0
    while True:
        head = buf.read(1)
        if not head:
            raise FooterError("truncated struct")
        if head[0] == _STOP:
            return out
        delta, kind = head[0] >> 4, head[0] & 0x0F
        fid = last + delta if delta else _zigzag(_varint(buf))
        value = kind == _TRUE if kind in (_TRUE, _FALSE) else _read_value(buf, kind)
        out[fid], last = (kind, value), fid


def _write_varint(out: bytearray, n: int) -> None:
    while True:
        byte = n & 0x7F
        n >>= 7
        if n:
            out.append(byte | 0x80)
        else:
            out.append(byte)
            return


def _write_value(out: bytearray, kind: int, value: Any) -> None:
    if kind in (_TRUE, _FALSE):
        out.append(_TRUE if value else _FALSE)
    elif kind == _I8:
        out += struct.pack("<b", value)
    elif kind in (_I16, _I32, _I64):
        _write_varint(out, (value << 1) ^ (value >> 63))
    elif kind == _DOUBLE:
        out += struct.pack("<d", value)
    elif kind == _BINARY:
        _write_varint(out, len(value))
        out += value
    elif kind in (_LIST, _SET):
        elem, items = value
        if len(items) < 15:
            out.append(len(items) << 4 | elem)
        else:
            out.append(0xF0 | elem)
            _write_varint(out, len(items))
        for item in items:
            _write_value(out, elem, item)
    elif kind == _MAP:
        k, v, items = value
        _write_varint(out, len(items))
        if items:
            out.append(k << 4 | v)
            for a, b in items:
                _write_value(out, k, a)
                _write_value(out, v, b)
    elif kind == _STRUCT:
        write_struct(out, value)
    else:
        raise FooterError(f"unknown thrift type {kind}")


def write_struct(out: bytearray, fields: dict[int, tuple[int, Any]]) -> None:
    last = 0
    for fid in sorted(fields):
        kind, value = fields[fid]
        wire = (_TRUE if value else _FALSE) if kind in (_TRUE, _FALSE) else kind
        if 0 < fid - last <= 15:
            out.append((fid - last) << 4 | wire)
        else:
            out.append(wire)
            _write_varint(out, (fid << 1) ^ (fid >> 63))
        if kind not in (_TRUE, _FALSE):
            _write_value(out, kind, value)
        last = fid
    out.append(_STOP)


# --- the footer -----------------------------------------------------------------------------------------


def reference_footer(schema: pa.Schema) -> dict[int, tuple[int, Any]]:
    """The FileMetaData pyarrow writes for `schema` (no rows): schema elements and key-value metadata."""
    sink = pa.BufferOutputStream()
    with pq.ParquetWriter(sink, schema) as writer:
        writer.write_table(schema.empty_table())
    data = sink.getvalue().to_pybytes()
    (length,) = struct.unpack("<I", data[-8:-4])
    return read_struct(io.BytesIO(data[-8 - length : -8]))


def _leaves(schema_elements: list[dict[int, tuple[int, Any]]]) -> list[tuple[list[bytes], int, int]]:
    """(path, physical type, max repetition level) of every leaf column, in file order."""
    leaves: list[tuple[list[bytes], int, int]] = []

    def walk(i: int, path: list[bytes], rep: int) -> int:
        element = schema_elements[i]
        name = element[4][1]
        children = element.get(5, (0, 0))[1]
        repeated = element.get(3, (0, 0))[1] == 2
        here = [*path, name] if i else []
        depth = rep + (1 if repeated else 0)
        i += 1
        if children == 0 and here:
            leaves.append((here, element[1][1], depth))
            return i
        for _ in range(children):
            i = walk(i, here, depth)
        return i

    walk(0, [], 0)
    return leaves


@dataclass
class _Chunk:
    start: int
    values: int = 0
    rows: int = 0
    compressed: int = 0
    uncompressed: int = 0
    data_offset: int | None = None
    dictionary_offset: int | None = None
    encodings: set[int] = field(default_factory=set)


def _page(data: bytes, offset: int) -> tuple[dict[int, tuple[int, Any]], int]:
    buf = io.BytesIO(data)
    buf.seek(offset)
    header = read_struct(buf)
    return header, buf.tell() - offset


def _scan_chunks(data: bytes, n_columns: int, values_per_row: list[int]) -> list[list[_Chunk]]:
    """The complete row groups of a footer-less file: per row group, one chunk per leaf column."""
    groups: list[list[_Chunk]] = []
    offset = len(MAGIC)
    while offset < len(data):
        chunks: list[_Chunk] = []
        rows = None
        try:
            for column in range(n_columns):
                chunk, offset = _read_chunk(data, offset, rows, values_per_row[column])
                rows = chunk.rows
                chunks.append(chunk)
        except (FooterError, KeyError, IndexError, struct.error):
            break  # the row group the kill cut short
        groups.append(chunks)
    return groups


def _read_chunk(data: bytes, offset: int, rows: int | None, per_row: int) -> tuple[_Chunk, int]:
    """One column chunk from `offset`: a dictionary page (when present) and data pages up to `rows` rows
    (the first column: up to the next dictionary page, which starts the next column)."""
    chunk = _Chunk(offset)
    while True:
        if offset >= len(data):
            if rows is None and chunk.values:
                break
            raise FooterError("the file ends inside a column chunk")
        header, size = _page(data, offset)
        kind, compressed = header[1][1], header[3][1]
        if offset + size + compressed > len(data):
            raise FooterError("the file ends inside a page")
        if kind == _DICTIONARY_PAGE:
            if chunk.dictionary_offset is not None or chunk.values:
                break  # the next column chunk starts
            chunk.dictionary_offset = offset
            chunk.encodings.add(header[7][1][2][1])
        elif kind in (_DATA_PAGE, _DATA_PAGE_V2):
            page = header[5][1] if kind == _DATA_PAGE else header[8][1]
            chunk.values += page[1][1]
            chunk.encodings.add(page[4 if kind == _DATA_PAGE_V2 else 2][1])
            if chunk.data_offset is None:
                chunk.data_offset = offset
        chunk.compressed += size + compressed
        chunk.uncompressed += size + header[2][1]
        offset += size + compressed
        if rows is not None and chunk.values >= rows * per_row:
            break
    if chunk.data_offset is None or chunk.values % per_row:
        raise FooterError("a column chunk without whole rows")
    chunk.rows = chunk.values // per_row
    if rows is not None and chunk.rows != rows:
        raise FooterError("column chunks of different row counts")
    return chunk, offset


def repair(path: Path, schema: pa.Schema, values_per_row: list[int], codec: str = "snappy") -> int:
    """Give the footer-less Parquet file `path` a footer listing its complete row groups (written by pyarrow
    with `schema`; `values_per_row`: leaf values per row of each leaf column). Returns the rows kept."""
    data = path.read_bytes()
    if not data.startswith(MAGIC):
        raise FooterError("not a Parquet file")
    meta = reference_footer(schema)
    schema_elements = meta[2][1][1]
    leaves = _leaves(schema_elements)
    if len(leaves) != len(values_per_row):
        raise FooterError("the schema does not match the dataset's features")
    groups = _scan_chunks(data, len(leaves), values_per_row)
    row_groups = []
    end = len(MAGIC)
    for ordinal, chunks in enumerate(groups):
        columns = []
        for chunk, (leaf_path, physical, _) in zip(chunks, leaves, strict=True):
            col = {
                1: (_I32, physical),
                2: (_LIST, (_I32, sorted(chunk.encodings | {3}))),  # RLE levels
                3: (_LIST, (_BINARY, leaf_path)),
                4: (_I32, CODECS[codec]),
                5: (_I64, chunk.values),
                6: (_I64, chunk.uncompressed),
                7: (_I64, chunk.compressed),
                9: (_I64, chunk.data_offset),
            }
            if chunk.dictionary_offset is not None:
                col[11] = (_I64, chunk.dictionary_offset)
            columns.append({2: (_I64, chunk.start), 3: (_STRUCT, col)})
        row_groups.append(
            {
                1: (_LIST, (_STRUCT, columns)),
                2: (_I64, sum(c.uncompressed for c in chunks)),
                3: (_I64, chunks[0].rows),
                5: (_I64, chunks[0].start),
                6: (_I64, sum(c.compressed for c in chunks)),
                7: (_I16, ordinal),
            }
        )
        end = chunks[-1].start + chunks[-1].compressed
    footer = {k: v for k, v in meta.items() if k not in (3, 4)}
    footer[3] = (_I64, sum(g[3][1] for g in row_groups))
    footer[4] = (_LIST, (_STRUCT, row_groups))
    out = bytearray()
    write_struct(out, footer)
    path.write_bytes(data[:end] + bytes(out) + struct.pack("<I", len(out)) + MAGIC)
    return footer[3][1]
