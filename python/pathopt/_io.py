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

__all__ = ["InputError", "atomic_write", "file_problem", "location", "read_text"]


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


def file_problem(path: Union[str, os.PathLike]) -> Optional[str]:
    """Why ``path`` is not a file to read, in words (``"does not exist"``, ``"is a folder, not a file"``,
    ``"is a symbolic link loop"``, ...), or None when it is a regular file."""
    import errno
    import stat
    try:
        st = os.stat(path)
    except OSError as e:
        if e.errno == errno.ELOOP:
            return "is a symbolic link loop (too many levels of symbolic links)"
        if e.errno == errno.ENOENT:
            return ("is a broken symbolic link (its target does not exist)" if os.path.islink(path)
                    else "does not exist")
        if e.errno == errno.ENOTDIR:
            return "does not exist (a part of the path is a file, not a folder)"
        return f"cannot be read ({e.strerror or e})"
    if stat.S_ISDIR(st.st_mode):
        return "is a folder, not a file"
    if not stat.S_ISREG(st.st_mode):
        return "is not a regular file"
    return None


def _byte_line(data: bytes, offset: int) -> int:
    return data.count(b"\n", 0, offset) + 1


def read_text(path: Union[str, os.PathLike], what: str, *, latin1_fallback: bool = False) -> str:
    """The text of a user's file, decoded as UTF-8 (a leading byte-order mark is dropped).

    ``what`` names the file in messages (``"targets"``, ``"robot file"``, ...). Raises
    :class:`InputError` naming the file and the line for: an unreadable file; a NUL byte (a binary
    file, not text); bytes that are not UTF-8 (e.g. a Latin-1 ``é``), with the byte offset. With
    ``latin1_fallback`` non-UTF-8 text is read as ISO-8859-1 instead (RobotWare writes RAPID
    modules that way). Line ends are left as they are.
    """
    name = os.fspath(path)
    try:
        with open(name, "rb") as f:
            data = f.read()
    except OSError as e:
        why = file_problem(name)
        if why is None or why == "does not exist":  # the system's words for a plain missing file
            why = e.strerror or str(e)
        raise InputError(f"cannot read {what}: {why}", path=name) from None
    nul = data.find(b"\x00")
    if nul >= 0:
        raise InputError(f"cannot read {what}: a binary file, not text (NUL byte at byte {nul})",
                         path=name, line=_byte_line(data, nul)) from None
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError as e:
        if latin1_fallback:
            return data.decode("latin-1")
        raise InputError(f"cannot read {what}: not UTF-8 text ({e.reason} at byte {e.start}: "
                         f"0x{data[e.start]:02x}; save the file as UTF-8)",
                         path=name, line=_byte_line(data, e.start)) from None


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
