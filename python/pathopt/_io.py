"""File helpers of pathopt: located input errors and atomic output files.

Every problem with a user's file is raised as :class:`InputError`, a :class:`pathopt.Error`
(itself a ``ValueError``) whose message reads ``FILE:LINE: field: what is wrong``; the parts that
do not apply are left out. The command line prints that message as one line.
"""
from __future__ import annotations

import os
import tempfile
from pathlib import Path
from typing import Optional, Union

from pathopt._core import Error

__all__ = ["InputError", "atomic_write", "location"]


def location(path: Optional[str] = None, line: Optional[int] = None, field: Optional[str] = None) -> str:
    """``"FILE:LINE: field: "`` with the absent parts left out (``""`` when all are absent)."""
    out = ""
    if path is not None:
        out = str(path) + (f":{line}" if line is not None else "") + ": "
    elif line is not None:
        out = f"line {line}: "
    if field:
        out += f"{field}: "
    return out


class InputError(Error):
    """A problem in a user's input, located: ``path`` (str or None), ``line`` (1-based or None),
    ``field`` (a column, key path or option name, or None) and ``reason`` (the bare message)."""

    def __init__(self, reason: str, *, path: Optional[str] = None, line: Optional[int] = None,
                 field: Optional[str] = None):
        self.path = None if path is None else str(path)
        self.line = line
        self.field = field
        self.reason = reason
        super().__init__(location(self.path, line, field) + reason)

    def __reduce__(self):  # keep the keyword-only constructor picklable
        return (_make_input_error, (self.reason, self.path, self.line, self.field))


def _make_input_error(reason, path, line, field):
    return InputError(reason, path=path, line=line, field=field)


def atomic_write(path: Union[str, os.PathLike], data: Union[str, bytes]) -> Path:
    """Write ``data`` (str: UTF-8; bytes: as is) to ``path`` so that it is never left partial.

    The data go to a temporary file in the same directory, are flushed to disk, and the file is
    renamed over ``path`` with ``os.replace`` (atomic on POSIX and Windows). On any error the
    temporary file is removed and ``path`` is untouched. A new file gets the usual permissions
    (0666 minus the umask); an existing file keeps its mode. Returns ``path`` as a Path.
    """
    target = Path(path)
    payload = data.encode("utf-8") if isinstance(data, str) else bytes(data)
    directory = target.parent if str(target.parent) else Path(".")
    try:
        mode = target.stat().st_mode & 0o7777
    except FileNotFoundError:
        umask = os.umask(0)
        os.umask(umask)
        mode = 0o666 & ~umask
    fd, tmp_name = tempfile.mkstemp(dir=directory, prefix=f".{target.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as tmp:
            tmp.write(payload)
            tmp.flush()
            os.fsync(tmp.fileno())
        os.chmod(tmp_name, mode)
        os.replace(tmp_name, target)
    except BaseException:
        try:
            os.unlink(tmp_name)
        except FileNotFoundError:
            pass
        raise
    return target
