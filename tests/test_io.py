"""Files the package writes: atomically, and with the mode the user's umask gives."""

from __future__ import annotations

import os

import pytest

from skidsteer_env.io import atomic_path, write_json


def test_written_files_get_the_usual_mode_not_mkstemps_0600(tmp_path):
    path = write_json(tmp_path / "a.json", {"x": 1})
    mask = os.umask(0o022)
    os.umask(mask)
    assert path.stat().st_mode & 0o777 == 0o666 & ~mask


def test_a_failed_write_leaves_the_old_file_and_no_temporary(tmp_path):
    target = tmp_path / "b.txt"
    target.write_text("old")
    with pytest.raises(RuntimeError), atomic_path(target) as tmp:
        tmp.write_text("half")
        raise RuntimeError("stopped")
    assert target.read_text() == "old"
    assert [p.name for p in tmp_path.iterdir()] == ["b.txt"]
