"""Result files: atomic JSON, CSV and PNG writers, and where the bundled assets live.

Every writer goes through a temporary file in the same folder and an ``os.replace``, so an
interrupted run never leaves a half-written result behind. A command that writes a folder of
results writes it into a temporary folder beside it (:func:`staged_folder`, named
``.NAME.partial-*``) and moves it into place at the end, so an interrupted command leaves no
output folder that looks complete.
"""

from __future__ import annotations

import contextlib
import json
import math
import os
import shutil
import signal
import tempfile
import threading
from collections.abc import Iterable, Iterator, Mapping
from pathlib import Path
from typing import Any

import numpy as np

ASSETS_DIR = Path(
    os.environ.get("SKIDSTEER_ASSETS", Path(__file__).resolve().parent.parent / "assets")
)


def asset_path(*parts: str) -> Path:
    """Path of a bundled data file under ``assets/`` (override the folder with SKIDSTEER_ASSETS)."""
    return ASSETS_DIR.joinpath(*parts)


def _read_umask() -> int:
    mask = os.umask(0o022)  # the only way to read it; read once, at import, before any thread
    os.umask(mask)
    return mask


_UMASK = _read_umask()


_LOCAL = threading.local()  # .staged: this thread's open staged() blocks' finished files


def _staged() -> list[list[tuple[str, Path]]]:
    if not hasattr(_LOCAL, "staged"):
        _LOCAL.staged = []
    return _LOCAL.staged


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike, suffix: str = "") -> Iterator[Path]:
    """Yield a temporary path next to ``path``; move it into place only if the block succeeds
    (inside :func:`staged`: when the staged block ends)."""
    target = Path(path)
    target.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(
        prefix=f".{target.name}.", suffix=suffix or target.suffix, dir=target.parent
    )
    os.close(fd)
    try:
        yield Path(tmp)
        os.chmod(tmp, 0o666 & ~_UMASK)  # mkstemp makes 0600; written files get the usual mode
        if _staged():
            _staged()[-1].append((tmp, target))
            tmp = None
        else:
            os.replace(tmp, target)
    finally:
        if tmp is not None and os.path.exists(tmp):
            os.unlink(tmp)


@contextlib.contextmanager
def staged() -> Iterator[None]:
    """The files written atomically in this block are moved into place together, in the order
    they were written, when it ends; if it fails none is (the earlier files stay as they
    were): a result folder is never a mixture of two runs or half of one."""
    _staged().append([])
    try:
        yield
        for tmp, target in _staged()[-1]:
            os.replace(tmp, target)
    finally:
        for tmp, _ in _staged().pop():
            if os.path.exists(tmp):
                os.unlink(tmp)


@contextlib.contextmanager
def staged_folder(path: str | os.PathLike) -> Iterator[Path]:
    """Yield a new temporary folder beside ``path``; when the block succeeds its entries are
    moved into ``path`` (the folder itself renamed when ``path`` does not exist or is empty;
    else entry by entry, replacing files of the same name, with SIGINT and SIGTERM held off
    until every entry is in place). On any exception, KeyboardInterrupt included, the
    temporary folder is removed and ``path`` is left as it was."""
    target = Path(path)
    target.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{target.name}.partial-", dir=target.parent))
    try:
        os.chmod(tmp, 0o777 & ~_UMASK)
        yield tmp
        _move_into(tmp, target)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


def _move_into(tmp: Path, target: Path) -> None:
    held = {signal.SIGINT, signal.SIGTERM}
    mask = getattr(signal, "pthread_sigmask", None)  # POSIX
    old = mask(signal.SIG_BLOCK, held) if mask else None
    try:
        if target.is_dir() and not any(target.iterdir()):
            target.rmdir()
        if not target.exists():
            os.rename(tmp, target)
            return
        _merge(tmp, target)
    finally:
        if mask:
            mask(signal.SIG_SETMASK, old)


def _merge(source: Path, target: Path) -> None:
    """Move every entry of ``source`` into the existing folder ``target``."""
    for entry in source.iterdir():
        dest = target / entry.name
        if entry.is_dir() and dest.is_dir():
            _merge(entry, dest)
        else:
            if dest.is_dir():
                shutil.rmtree(dest)
            os.replace(entry, dest)


def _jsonable(value: Any) -> Any:
    if isinstance(value, Mapping):
        return {str(k): _jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_jsonable(v) for v in value]
    if isinstance(value, np.ndarray):
        return [_jsonable(v) for v in value.tolist()]
    if isinstance(value, (np.bool_, bool)):
        return bool(value)
    if isinstance(value, (np.integer,)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        value = float(value)
        return value if math.isfinite(value) else None
    return value


def to_jsonable(value: Any) -> Any:
    """Convert numpy scalars/arrays to plain Python; non-finite floats become ``None``."""
    return _jsonable(value)


def write_json(path: str | os.PathLike, data: Any) -> Path:
    """Write ``data`` as indented JSON, atomically."""
    with atomic_path(path) as tmp:
        tmp.write_text(json.dumps(_jsonable(data), indent=2) + "\n")
    return Path(path)


def write_csv(
    path: str | os.PathLike, columns: Mapping[str, Any], exact: tuple[str, ...] = ()
) -> Path:
    """Write equal-length columns (``name -> 1-D array``) as CSV with a header, atomically:
    9 significant digits, 17 (every bit of a float64) for the columns named in ``exact``; NaN
    cells are left empty."""
    names = list(columns)
    data = [np.asarray(columns[n], dtype=float).reshape(-1) for n in names]
    lengths = {len(d) for d in data}
    if len(lengths) > 1:
        raise ValueError(f"columns have different lengths: {sorted(lengths)}")
    table = np.column_stack(data) if data else np.zeros((0, 0))
    return write_csv_blocks(path, names, [table], exact)


def write_csv_blocks(
    path: str | os.PathLike,
    names: list[str],
    blocks: Iterable[np.ndarray],
    exact: tuple[str, ...] = (),
) -> Path:
    """:func:`write_csv` of rows given block by block (each (rows, len(names))), so a table
    larger than memory streams through: the same text as the whole table at once."""
    fmt = ",".join("%.17g" if n in exact else "%.9g" for n in names) or "%.9g"
    with atomic_path(path) as tmp, tmp.open("w") as f:
        if names:
            f.write(",".join(names) + "\n")
        for block in blocks:
            f.writelines(_csv_line(fmt % tuple(row)) for row in block.tolist())
    return Path(path)


def _csv_line(line: str) -> str:
    """A formatted CSV row with its ``nan`` cells emptied (missing samples), and its newline."""
    if "nan" in line:
        line = ",".join("" if c == "nan" else c for c in line.split(","))
    return line + "\n"


def read_csv(path: str | os.PathLike) -> dict[str, np.ndarray]:
    """Read a CSV written by :func:`write_csv` back into named columns (empty cells NaN)."""
    path = Path(path)
    with path.open() as f:
        names = f.readline().strip().split(",")
    table = np.genfromtxt(path, delimiter=",", skip_header=1, ndmin=2, filling_values=np.nan)
    return {n: table[:, i] for i, n in enumerate(names)}


def save_figure(fig: Any, path: str | os.PathLike) -> Path:
    """Save a matplotlib figure as PNG atomically and close it."""
    import matplotlib.pyplot as plt

    with atomic_path(path, suffix=".png") as tmp:
        fig.savefig(tmp, dpi=110, bbox_inches="tight", format="png")
    plt.close(fig)
    return Path(path)
