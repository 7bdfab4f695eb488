"""Binary per-triangle and per-spring logs for big shells: appendable ``.npy`` files.

A CSV row of every spring length of a 10^6-vertex shell is 3 * 10^6 numbers printed with
``repr``: about 60 MB of text per row, and seconds to write. When a run logs more than
:data:`BINARY_VALUES` triangle areas and spring lengths per row, :class:`~openmm_shell.run.log.RunLog`
writes them instead to ``triangle_areas.npy`` and ``spring_lengths.npy``: each a 1-D array of
records ``(time, values)``, ``values`` a (R, K) float64 block (R replicas, K logged triangles or
springs), readable with ``np.load(path, mmap_mode="r")`` without loading the whole file.

Why ``.npy`` rather than HDF5: the format is NumPy's own (no dependency, readable by every
NumPy), a record is a fixed number of bytes so a file is cut back to any row count by
truncation, and the same kill-safety rule as the DCD writer holds: rows are written in chunks
(:data:`CHUNK_BYTES`), each chunk is flushed before the header's row count is raised, so a
killed run leaves a file whose header counts only complete rows (a torn chunk after them is
ignored by ``np.load`` and cut off on resume). An HDF5 file killed while open can lose its
metadata (h5py's documentation: a file not closed cleanly may be corrupt, unless written in
SWMR mode), which would make the log unreadable rather than short.
"""

from __future__ import annotations

import ast
import os
from pathlib import Path

import numpy as np

#: Triangle areas plus spring lengths per logged row above which they go to binary files.
BINARY_VALUES = 1000
#: The binary logs a run directory can hold (triangle areas, spring lengths).
BINARY_FILES = ("triangle_areas.npy", "spring_lengths.npy")
#: Rows are buffered and written (then counted in the header) once they reach this many bytes.
CHUNK_BYTES = 8 * 2**20
#: Header bytes (magic, version, length, dict padded): room for any row count, the same for every count.
HEADER_BYTES = 256


def record_dtype(replicas: int, count: int) -> np.dtype:
    """The record of one logged time: ``time`` float64 and ``values`` (replicas, count) float64."""
    return np.dtype([("time", "<f8"), ("values", "<f8", (replicas, count))])


def _header(dtype: np.dtype, rows: int) -> bytes:
    """A .npy version 1.0 header of exactly :data:`HEADER_BYTES` bytes for ``rows`` records."""
    descr = np.lib.format.dtype_to_descr(dtype)
    text = f"{{'descr': {descr!r}, 'fortran_order': False, 'shape': ({rows},), }}"
    head = b"\x93NUMPY\x01\x00"
    room = HEADER_BYTES - len(head) - 2
    if len(text) + 1 > room:
        raise ValueError(f"record type too long for a {HEADER_BYTES}-byte header")
    body = (text + " " * (room - len(text) - 1) + "\n").encode("latin1")
    return head + len(body).to_bytes(2, "little") + body


class BinaryLog:
    """One appendable ``.npy`` log of (time, (R, K) values) records.

    Parameters
    ----------
    path : Path
    replicas, count : int
        R and K of each record's values.
    resume_bytes : int, optional
        Reopen an existing file cut back to this size (a checkpoint's; whole records only).
    """

    def __init__(self, path: Path, replicas: int, count: int, resume_bytes: int | None = None) -> None:
        self.path, self.dtype = Path(path), record_dtype(replicas, count)
        self.buffer: list[np.ndarray] = []
        self.buffered = 0
        if resume_bytes is None:
            self.rows = 0
            self._file = open(self.path, "w+b")
            self._file.write(_header(self.dtype, 0))
        else:
            self.rows = (resume_bytes - HEADER_BYTES) // self.dtype.itemsize
            self._file = open(self.path, "r+b")
            self._file.truncate(HEADER_BYTES + self.rows * self.dtype.itemsize)
            self._write_count()
        self._file.flush()

    def append(self, time: float, values: np.ndarray) -> None:
        """Buffer one record (values (R, K) float64); write the buffer once it holds a chunk."""
        record = np.empty(1, dtype=self.dtype)
        record["time"], record["values"] = time, values
        self.buffer.append(record)
        self.buffered += self.dtype.itemsize
        if self.buffered >= CHUNK_BYTES:
            self.flush()

    def flush(self) -> None:
        """Write the buffered records, flush them, then count them in the header."""
        if not self.buffer:
            return
        self._file.seek(0, os.SEEK_END)
        self._file.write(np.concatenate(self.buffer).tobytes())
        self._file.flush()
        self.rows += len(self.buffer)
        self.buffer, self.buffered = [], 0
        self._write_count()

    def _write_count(self) -> None:
        self._file.seek(0)
        self._file.write(_header(self.dtype, self.rows))
        self._file.flush()

    def size(self) -> int:
        """Bytes on disk after writing the buffer: the size to resume from."""
        self.flush()
        return HEADER_BYTES + self.rows * self.dtype.itemsize

    def fileno(self) -> int:
        """The file descriptor (to sync it to the disk, after :meth:`size` has written the buffer)."""
        return self._file.fileno()

    def close(self) -> None:
        """Flush and close the file."""
        try:
            self.flush()
        finally:
            self._file.close()


def read_binary_log(path: str | Path) -> np.ndarray:
    """The complete records of a binary log (times ``["time"]`` (F,), values ``["values"]``
    (F, R, K)), memory-mapped read-only when there are any; bytes after the header's count (a
    torn chunk) are left out."""
    return np.load(path, mmap_mode="r") if header_rows(path) else np.load(path)


def header_rows(path: str | Path) -> int:
    """The row count in a binary log's header."""
    with open(path, "rb") as handle:
        handle.seek(10)
        text = handle.read(HEADER_BYTES - 10).decode("latin1")
    return int(ast.literal_eval(text.strip())["shape"][0])
