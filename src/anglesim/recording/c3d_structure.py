"""The structure of a C3D file, checked before ezc3d reads it.

ezc3d trusts the counts and offsets a file states: a parameter section damaged on disk
(a bad length, a dimension past its record) can make it read outside its buffers and
crash the whole process, which no ``try`` can catch. :func:`check_c3d_structure` walks
the header and every parameter record in pure Python and refuses, as a
:class:`~anglesim.recording.errors.RecordingError` naming the file, the record and the
byte, any file whose stated sizes do not fit inside it.

The layout (C3D.org, "The C3D File Format User Guide", ch. 3): 512-byte blocks; the
header's first byte is the parameter section's block (1-based) and its second 0x50;
the parameter section begins with 4 bytes (the third its block count, the fourth the
processor type: 84 Intel, 85 DEC, 86 MIPS), then records: name length (int8, negative
when locked, 0 at the end), group id (int8, negative for a group), the name, the offset
to the next record (int16, from its own position, 0 for the last), then for a parameter
its type (-1 char, 1 byte, 2 int16, 4 float), dimension count, dimensions and data;
then a description length and description.
"""

from __future__ import annotations

import struct
from pathlib import Path

from .errors import RecordingError

BLOCK = 512
PROCESSORS = {84: "<", 85: "<", 86: ">"}  # Intel, DEC (integers as Intel), MIPS
TYPES = {-1: 1, 1: 1, 2: 2, 4: 4}
MAX_DIMENSIONS = 7


def _bad(path: Path, series: str, problem: str) -> RecordingError:
    return RecordingError(path, series, None, problem, context="the file is damaged or not a C3D file")


def check_c3d_structure(path: str | Path) -> None:
    """Refuse a C3D file whose header or parameter section does not hold together.

    Raises
    ------
    RecordingError
        Naming the file, the part (``header``, ``parameter section``, or a parameter
        record by its group and name) and what does not fit.
    """
    path = Path(path)
    try:
        data = path.read_bytes()
    except FileNotFoundError:
        raise
    except OSError as exc:
        raise RecordingError(path, "<c3d>", None, f"cannot be read ({exc.strerror or exc})") from None
    if len(data) < BLOCK:
        raise _bad(path, "header", f"is incomplete: the file has {len(data)} bytes, a C3D header {BLOCK}")
    first, magic = data[0], data[1]
    if magic != 0x50:
        raise _bad(path, "header", f"has 0x{magic:02x} where a C3D file has 0x50 (byte 1)")
    start = (first - 1) * BLOCK
    if first < 2 or start + 4 > len(data):
        raise _bad(path, "header", f"places the parameter section at block {first}, outside the file")
    n_blocks, processor = data[start + 2], data[start + 3]
    if processor not in PROCESSORS:
        raise _bad(path, "parameter section", f"names processor type {processor} (byte {start + 3}); "
                                              "C3D knows 84, 85 and 86")
    end = start + n_blocks * BLOCK
    if n_blocks < 1 or end > len(data):
        raise _bad(path, "parameter section", f"claims {n_blocks} blocks from byte {start}, past the end of the "
                                              f"file ({len(data)} bytes): the file is truncated")
    order = PROCESSORS[processor]
    _check_records(path, data, start + 4, end, order)


def _check_records(path: Path, data: bytes, at: int, end: int, order: str) -> None:
    groups: dict[int, str] = {}
    while True:
        if at + 2 > end:
            raise _bad(path, "parameter section", f"runs past its end at byte {at} with no closing record")
        name_length = abs(struct.unpack_from("b", data, at)[0])
        group = struct.unpack_from("b", data, at + 1)[0]
        if name_length == 0:
            return
        name_end = at + 2 + name_length
        if name_end + 2 > end:
            raise _bad(path, "parameter section", f"has a record at byte {at} whose name runs past the section")
        name = data[at + 2:name_end].decode("ascii", errors="replace")
        what = f"group {name}" if group < 0 else f"{groups.get(group, f'group {group}')}:{name}"
        offset = struct.unpack_from(f"{order}h", data, name_end)[0]
        record_end = name_end + offset
        if offset != 0 and (offset < 2 or record_end > end):
            raise _bad(path, what, f"points its next record to byte {record_end} (byte {name_end}), outside the "
                                   f"parameter section (bytes to {end})")
        limit = record_end if offset else end
        cursor = name_end + 2
        if group > 0:
            if cursor + 2 > limit:
                raise _bad(path, what, f"is cut short at byte {cursor}")
            kind, n_dims = struct.unpack_from("bB", data, cursor)
            if kind not in TYPES or n_dims > MAX_DIMENSIONS:
                raise _bad(path, what, f"has data type {kind} with {n_dims} dimensions (byte {cursor}); C3D "
                                       f"types are -1, 1, 2, 4 with at most {MAX_DIMENSIONS} dimensions")
            cursor += 2
            if cursor + n_dims > limit:
                raise _bad(path, what, f"has dimensions past its record (byte {cursor})")
            size = TYPES[kind]
            for d in data[cursor:cursor + n_dims]:
                size *= d
            cursor += n_dims + size
            if cursor > limit:
                raise _bad(path, what, f"states {size} bytes of data, past its record (which ends at byte {limit})")
        else:
            groups[-group] = name
        if cursor + 1 > limit or cursor + 1 + data[cursor] > limit:
            raise _bad(path, what, f"has a description past its record (byte {cursor})")
        if offset == 0:
            return
        at = record_end


__all__ = ["check_c3d_structure"]
