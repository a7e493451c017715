"""Recorded signals: rows of named floats, kept in memory or spooled to disk as a run goes.

A :class:`Recorder` takes rows (``{name: float}``, the same names each row) and keeps them as
float64 blocks of :data:`BLOCK_ROWS` rows, column by column: 8 bytes a value (a row of dicts
of numpy scalars cost ~100 bytes a value, ~1.4 MB per simulated second of a course run). A
:class:`SpoolRecorder` writes each full block to an unlinked temporary file (nothing is left
behind, even by a killed process), so the memory a run holds does not grow with its length;
its :meth:`~Recorder.columns` is a :class:`Signals` mapping that reads a column back when asked
for it, and :meth:`Signals.downsampled` gives what a plot needs. Values come back bit for bit.
"""

from __future__ import annotations

import tempfile
from collections.abc import Iterator, Mapping, Sequence

import numpy as np

BLOCK_ROWS = 1024  # rows a block holds: ~1.2 MB for a course run's ~150 signals
_F8 = np.dtype(float).itemsize


class Recorder:
    """Rows of named floats in memory; :meth:`columns` gives them as arrays (``time_s``
    first when the rows start with it). ``names`` may be fixed up front (else the first
    row's)."""

    def __init__(self, names: Sequence[str] | None = None) -> None:
        self.names: tuple[str, ...] | None = None
        self.rows = 0
        self._blocks: list[np.ndarray] = []  # full blocks (n_names, BLOCK_ROWS)
        self._buf = np.empty((0, BLOCK_ROWS))
        if names is not None:
            self._start(tuple(names))

    def _start(self, names: tuple[str, ...]) -> None:
        self.names = names
        self._index = {n: j for j, n in enumerate(names)}
        self._buf = np.empty((len(names), BLOCK_ROWS))

    def append(self, row: Mapping[str, float]) -> None:
        """Add a row; its names are the first row's (a missing one: KeyError)."""
        if self.names is None:
            self._start(tuple(row))
        if tuple(row) == self.names:
            self.append_values(row.values())
        else:
            self.append_values([row[n] for n in self.names])

    def append_values(self, values) -> None:
        """Add a row given as its values, in the order of ``names``."""
        k = self.rows % BLOCK_ROWS
        self._buf[:, k] = np.fromiter(values, float, len(self.names))
        self.rows += 1
        if k == BLOCK_ROWS - 1:
            self._store(self._buf)
            self._buf = np.empty_like(self._buf)

    def _store(self, block: np.ndarray) -> None:
        """Keep a full block (a spool writes it to disk instead)."""
        self._blocks.append(block)

    def _stored(self, i: int) -> np.ndarray:
        """Full block ``i`` (n_names, BLOCK_ROWS)."""
        return self._blocks[i]

    def _stored_column(self, i: int, j: int) -> np.ndarray:
        """Column ``j`` of full block ``i``."""
        return self._blocks[i][j]

    def _block(self, i: int) -> np.ndarray:
        """Block ``i`` as (n_names, rows); the last one may be the partly filled buffer."""
        if i == self.rows // BLOCK_ROWS:
            return self._buf[:, : self.rows % BLOCK_ROWS]
        return self._stored(i)

    def _column_part(self, i: int, j: int) -> np.ndarray:
        """Column ``j`` of block ``i``."""
        if i == self.rows // BLOCK_ROWS:
            return self._buf[j, : self.rows % BLOCK_ROWS]
        return self._stored_column(i, j)

    @property
    def n_blocks(self) -> int:
        return -(-self.rows // BLOCK_ROWS)

    def blocks(self) -> Iterator[np.ndarray]:
        """The rows block by block, each (n_names, rows) (columns first)."""
        for i in range(self.n_blocks):
            yield self._block(i)

    def column(self, name: str) -> np.ndarray:
        """Every recorded value of ``name`` (KeyError for a name never recorded)."""
        if self.names is None:
            raise KeyError(name)
        j = self._index[name]
        out = np.empty(self.rows)
        for i in range(self.n_blocks):
            part = self._column_part(i, j)
            out[i * BLOCK_ROWS : i * BLOCK_ROWS + len(part)] = part
        return out

    def columns(self) -> dict[str, np.ndarray]:
        """The recorded signals as arrays by name (nothing recorded: empty)."""
        if not self.rows:
            return {}
        table = np.concatenate(list(self.blocks()), axis=1)
        return {n: table[j] for j, n in enumerate(self.names)}


class SpoolRecorder(Recorder):
    """A :class:`Recorder` whose full blocks go to an unlinked temporary file (in ``folder``,
    default the system's temporary folder): its memory is one block however long the run."""

    def __init__(self, names: Sequence[str] | None = None, folder: str | None = None) -> None:
        super().__init__(names)
        # unlinked at once: closed with this object (or the process), nothing stays on disk
        self._file = tempfile.TemporaryFile(prefix="skidsteer-spool-", dir=folder)  # noqa: SIM115
        self._written = 0

    def _store(self, block: np.ndarray) -> None:
        self._file.seek(self._written * block.size * _F8)
        block.tofile(self._file)
        self._written += 1

    def _read(self, offset: int, count: int) -> np.ndarray:
        self._file.seek(offset * _F8)
        return np.fromfile(self._file, dtype=float, count=count)

    def _stored(self, i: int) -> np.ndarray:
        n = len(self.names)
        return self._read(i * n * BLOCK_ROWS, n * BLOCK_ROWS).reshape(n, BLOCK_ROWS)

    def _stored_column(self, i: int, j: int) -> np.ndarray:
        return self._read((i * len(self.names) + j) * BLOCK_ROWS, BLOCK_ROWS)

    def columns(self) -> Signals:
        """The recorded signals as a :class:`Signals` mapping (read from disk on access)."""
        return Signals(self)

    def close(self) -> None:
        """Free the spool (its file is unlinked already: closing returns the disk space)."""
        self._file.close()


class Signals(Mapping):
    """Spooled signals by name: ``signals[name]`` reads that column back (8 bytes a row);
    :meth:`blocks` and :meth:`downsampled` read the rows a block at a time."""

    def __init__(self, recorder: Recorder) -> None:
        self.recorder = recorder

    def __getitem__(self, name: str) -> np.ndarray:
        return self.recorder.column(name)

    def __iter__(self) -> Iterator[str]:
        return iter(self.recorder.names or ())

    def __contains__(self, name: object) -> bool:
        return name in (self.recorder.names or ())

    def __len__(self) -> int:
        return len(self.recorder.names or ()) if self.recorder.rows else 0

    @property
    def rows(self) -> int:
        return self.recorder.rows

    def blocks(self) -> Iterator[np.ndarray]:
        """The rows block by block, each (n_names, rows)."""
        return self.recorder.blocks()

    def downsampled(self, max_rows: int) -> dict[str, np.ndarray]:
        """About ``max_rows`` rows for a plot (two more a block), as arrays by name: all when
        there are no more; else the first row, then every window of k rows as two, at the
        window's first and middle times, holding each signal's least and greatest value in
        the window in the order they came (a spike survives; min-max decimation), then the
        last row."""
        n, names = self.rows, self.recorder.names
        if n <= max_rows:
            return dict(self.recorder.columns()) if n else {}
        k = -(-2 * n // max_rows)
        t = names.index("time_s") if "time_s" in names else None
        parts = [self.recorder._block(0)[:, :1]]
        for block in self.blocks():
            full = block.shape[1] // k * k
            parts.append(_envelope(block[:, :full].reshape(len(names), -1, k), t))
            if full < block.shape[1]:
                parts.append(_envelope(block[:, None, full:], t))
        parts.append(self.recorder._block(self.recorder.n_blocks - 1)[:, -1:])
        table = np.concatenate(parts, axis=1)
        return {name: table[j] for j, name in enumerate(names)}


def _envelope(windows: np.ndarray, t: int | None) -> np.ndarray:
    """(n_names, windows, k) rows as (n_names, 2 windows): each window's extremes in the order
    they came; row ``t`` (time) the window's first and middle values."""
    lo_i = windows.argmin(axis=2)[..., None]
    hi_i = windows.argmax(axis=2)[..., None]
    lo = np.take_along_axis(windows, lo_i, 2)[..., 0]
    hi = np.take_along_axis(windows, hi_i, 2)[..., 0]
    low_first = lo_i[..., 0] <= hi_i[..., 0]
    out = np.stack([np.where(low_first, lo, hi), np.where(low_first, hi, lo)], axis=2)
    if t is not None:
        out[t] = windows[t][:, [0, windows.shape[2] // 2]]
    return out.reshape(windows.shape[0], -1)
