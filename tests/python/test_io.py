"""pathopt._io.atomic_write: output files are never left partial."""
import os
import stat

import pytest

import pathopt
from pathopt import _io


def test_writes_text_and_bytes(tmp_path):
    f = tmp_path / "out.txt"
    assert pathopt.atomic_write(f, "länge 1.0 m\n") == f
    assert f.read_bytes() == "länge 1.0 m\n".encode("utf-8")
    pathopt.atomic_write(str(f), b"\x00\x01")
    assert f.read_bytes() == b"\x00\x01"
    assert os.listdir(tmp_path) == ["out.txt"]


def test_new_file_gets_umask_permissions_and_existing_file_keeps_its_mode(tmp_path):
    umask = os.umask(0o022)
    try:
        new = tmp_path / "new.txt"
        _io.atomic_write(new, "x")
        assert stat.S_IMODE(new.stat().st_mode) == 0o644
        old = tmp_path / "old.txt"
        old.write_text("before")
        old.chmod(0o600)
        _io.atomic_write(old, "after")
        assert old.read_text() == "after"
        assert stat.S_IMODE(old.stat().st_mode) == 0o600
    finally:
        os.umask(umask)


@pytest.mark.parametrize("where", ["fsync", "replace"])
def test_a_failed_write_leaves_the_old_file_and_no_temporary(tmp_path, monkeypatch, where):
    f = tmp_path / "result.json"
    f.write_text('{"complete": true}')

    def boom(*args, **kwargs):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(_io.os, where, boom)
    with pytest.raises(OSError, match="No space left"):
        _io.atomic_write(f, "{" * 100000)
    monkeypatch.undo()
    assert f.read_text() == '{"complete": true}'
    assert os.listdir(tmp_path) == ["result.json"]


def test_missing_directory_is_an_oserror(tmp_path):
    with pytest.raises(OSError):
        _io.atomic_write(tmp_path / "no" / "such" / "dir.txt", "x")
