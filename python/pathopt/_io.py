"""File helpers of pathopt: located input errors and atomic output files.

Every problem with a user's file is raised as :class:`InputError`, a :class:`pathopt.Error`
(itself a ``ValueError``) whose message reads ``FILE:LINE: field: what is wrong``; the parts that
do not apply are left out. The command line prints that message as one line.
"""
from __future__ import annotations

import errno
import os
import re
import signal
import stat
import tempfile
import threading
from pathlib import Path
from typing import Optional, Union

from pathopt._core import Error

__all__ = ["InputError", "atomic_write", "file_problem", "location", "read_text", "read_bytes", "load_json",
           "check_json_nesting", "check_yaml_text", "check_yaml_tree", "csv_cells", "signals_deferred",
           "MAX_NESTING", "MAX_FILE_BYTES", "MAX_YAML_NODES"]

#: The deepest nesting of arrays/objects (JSON) or collections (YAML) a reader takes: pathopt's files
#: nest a few levels; a deeper one is refused by line before a recursive parser sees it.
MAX_NESTING = 64

#: The largest input file read whole [bytes] (a program of a million targets is well under it).
MAX_FILE_BYTES = 1 << 30

#: The most nodes a YAML document may expand to through its aliases (an alias bomb is refused).
MAX_YAML_NODES = 200_000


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
        return f"is {file_kind(st.st_mode)}, not a regular file"
    return None


def _byte_line(data: bytes, offset: int) -> int:
    return data.count(b"\n", 0, offset) + 1


_KIND = ((stat.S_ISFIFO, "a FIFO (named pipe)"), (stat.S_ISCHR, "a character device"),
         (stat.S_ISBLK, "a block device"), (stat.S_ISSOCK, "a socket"), (stat.S_ISDIR, "a folder"))


def file_kind(mode: int) -> str:
    for test, name in _KIND:
        if test(mode):
            return name
    return "not a regular file"


def read_bytes(path: Union[str, os.PathLike], what: str, *, limit: int = MAX_FILE_BYTES, follow: bool = True,
               dir_fd: Optional[int] = None, shown: Optional[str] = None) -> bytes:
    """The bytes of a regular file, read without ever blocking on it: the file is opened
    non-blocking (a FIFO does not hang the open), checked by type on the open descriptor (a FIFO,
    device, socket or folder is refused), and at most ``limit`` bytes are read (a larger file is
    refused with its size). ``follow=False``: a symbolic link is refused too (``O_NOFOLLOW``);
    ``dir_fd``: ``path`` is relative to that open folder. ``shown``: the name in messages (default
    ``path``). Every refusal is one :class:`InputError` naming the file."""
    name = os.fspath(path)
    shown = name if shown is None else shown
    flags = os.O_RDONLY | os.O_NONBLOCK | getattr(os, "O_CLOEXEC", 0) | (0 if follow else os.O_NOFOLLOW)
    try:
        fd = os.open(name, flags, dir_fd=dir_fd)
    except OSError as e:
        if e.errno == errno.ELOOP and not follow:
            raise InputError(f"cannot read {what}: a symbolic link (the files of a result folder are its own "
                             "regular files)", path=shown) from None
        why = file_problem(name) if dir_fd is None else None
        if why is None or why == "does not exist":
            why = e.strerror or str(e)
        raise InputError(f"cannot read {what}: {why}", path=shown) from None
    try:
        st = os.fstat(fd)
        if stat.S_ISDIR(st.st_mode):
            raise InputError(f"cannot read {what}: is a folder, not a file", path=shown)
        if not stat.S_ISREG(st.st_mode):
            raise InputError(f"cannot read {what}: is {file_kind(st.st_mode)}, not a regular file", path=shown)
        if st.st_size > limit:
            raise InputError(f"cannot read {what}: {st.st_size:,} bytes, more than the {limit:,} bytes it may "
                             "have", path=shown)
        chunks, got = [], 0
        while True:
            try:
                block = os.read(fd, min(1 << 20, limit + 1 - got))
            except BlockingIOError:  # pragma: no cover - not for a regular file
                break
            except OSError as e:
                raise InputError(f"cannot read {what}: {e.strerror or e}", path=shown) from None
            if not block:
                break
            chunks.append(block)
            got += len(block)
            if got > limit:
                raise InputError(f"cannot read {what}: more than the {limit:,} bytes it may have", path=shown)
        return b"".join(chunks)
    finally:
        os.close(fd)


def read_text(path: Union[str, os.PathLike], what: str, *, latin1_fallback: bool = False) -> str:
    """The text of a user's file, decoded as UTF-8 (a leading byte-order mark is dropped).

    ``what`` names the file in messages (``"targets"``, ``"robot file"``, ...). Raises
    :class:`InputError` naming the file and the line for: an unreadable file; a NUL byte (a binary
    file, not text); bytes that are not UTF-8 (e.g. a Latin-1 ``é``), with the byte offset. With
    ``latin1_fallback`` non-UTF-8 text is read as ISO-8859-1 instead (RobotWare writes RAPID
    modules that way). Line ends are left as they are.
    """
    name = os.fspath(path)
    data = read_bytes(name, what)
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


# --------------------------------------------------------------------------------------------
# Bounded parsing: JSON and YAML nesting, YAML alias expansion, CSV cells

_JSON_STRING = re.compile(r'"(?:[^"\\]|\\.)*"', re.S)


def check_json_nesting(text: str, path: Optional[str], limit: int = MAX_NESTING) -> None:
    """Refuse a JSON text whose arrays/objects nest deeper than ``limit``, naming the line where it
    does (linear in the text; run before a recursive parser sees it)."""
    if text.count("[") + text.count("{") <= limit:
        return
    import numpy as np
    bare = _JSON_STRING.sub(lambda m: " " * len(m.group(0)), text)  # same offsets, no brackets in strings
    b = np.frombuffer(bare.encode("utf-32-le"), dtype=np.uint32)
    step = (np.isin(b, (ord("["), ord("{"))).astype(np.int32) - np.isin(b, (ord("]"), ord("}"))).astype(np.int32))
    depth = np.cumsum(step)
    deep = np.flatnonzero(depth > limit)
    if deep.size:
        at = int(deep[0])
        raise InputError(f"arrays or objects nested more than {limit} deep", path=path,
                         line=text.count("\n", 0, at) + 1)


def load_json(text: str, path: Optional[str], *, limit: int = MAX_NESTING):
    """``json.loads(text)`` with its nesting bounded (:func:`check_json_nesting`) and every problem one
    :class:`InputError` naming ``path`` and the line; numbers that are not finite (``NaN``,
    ``Infinity``, ``1e999``) are refused."""
    import json
    if text.startswith("\ufeff"):
        text = text[1:]
    check_json_nesting(text, path, limit)

    def constant(name):
        raise ValueError(f"{name} is not a number JSON allows")

    try:
        return json.loads(text, parse_constant=constant)
    except json.JSONDecodeError as e:
        raise InputError(f"invalid JSON: {e.msg} (column {e.colno})", path=path, line=e.lineno) from None
    except (ValueError, RecursionError) as e:
        raise InputError(f"invalid JSON: {e}", path=path) from None


def check_yaml_text(text: str, path: Optional[str], loader: type, limit: int = MAX_NESTING) -> None:
    """Refuse a YAML text whose collections nest deeper than ``limit``, naming the line: the
    scanner's tokens are counted (no recursion), before the recursive composer sees the text."""
    import yaml
    starts = (yaml.BlockMappingStartToken, yaml.BlockSequenceStartToken, yaml.FlowMappingStartToken,
              yaml.FlowSequenceStartToken)
    ends = (yaml.BlockEndToken, yaml.FlowMappingEndToken, yaml.FlowSequenceEndToken)
    if text.count("\n") + text.count("[") + text.count("{") <= limit:
        return
    scanner = loader(text)
    depth = 0
    try:
        while True:
            tok = scanner.get_token()
            if tok is None:
                return
            if isinstance(tok, starts):
                depth += 1
                if depth > limit:
                    raise InputError(f"collections nested more than {limit} deep", path=path,
                                     line=tok.start_mark.line + 1)
            elif isinstance(tok, ends):
                depth -= 1
    except yaml.YAMLError:
        return  # the parser names it
    finally:
        scanner.dispose()


def check_yaml_tree(root, path: Optional[str], limit: int = MAX_YAML_NODES) -> None:
    """Refuse a YAML node tree that its aliases expand to more than ``limit`` nodes (an alias bomb),
    counted in one pass over the distinct nodes (each node's expanded size once)."""
    import yaml
    size: dict = {}
    stack = [(root, False)]
    while stack:
        node, done = stack.pop()
        if id(node) in size:
            continue
        if isinstance(node, yaml.MappingNode):
            kids = [n for kv in node.value for n in kv]
        elif isinstance(node, yaml.SequenceNode):
            kids = list(node.value)
        else:
            size[id(node)] = 1
            continue
        if done:
            total = 1 + sum(size[id(k)] for k in kids)
            if total > limit:
                raise InputError(f"its aliases expand to more than {limit:,} nodes (an alias bomb?)", path=path,
                                 line=node.start_mark.line + 1)
            size[id(node)] = total
        else:
            stack.append((node, True))
            stack.extend((k, False) for k in kids if id(k) not in size)


# ------------------------------------------------------------------------------------ YAML with line numbers

def yaml_line(node) -> int:
    """The 1-based line a YAML node starts on."""
    return node.start_mark.line + 1


def mapping_nodes(node) -> dict:
    """``{key text: (key node, value node)}`` of a YAML mapping node (scalar keys only)."""
    import yaml
    return {k.value: (k, v) for k, v in getattr(node, "value", []) if isinstance(k, yaml.ScalarNode)}


def format_loc(loc) -> str:
    """A location in a document as text: ``obstacles[2].box.size`` ("" for the root)."""
    out = ""
    for part in loc:
        if isinstance(part, int):
            out += f"[{part}]"
        else:
            out += ("." if out else "") + str(part)
    return out


def check_duplicate_keys(node, path: Optional[str], loc: tuple = (), seen_nodes: Optional[set] = None) -> None:
    """Refuse a mapping that repeats a key, naming the second one's line and where it is."""
    import yaml
    # each distinct node once (an alias is not walked again): linear in the document
    seen_nodes = set() if seen_nodes is None else seen_nodes
    if id(node) in seen_nodes:
        return
    seen_nodes.add(id(node))
    if isinstance(node, yaml.MappingNode):
        seen = {}
        for key, value in node.value:
            k = key.value if isinstance(key, yaml.ScalarNode) else None
            if k is not None and k in seen:
                raise InputError(f"duplicate key '{k}' (first on line {seen[k]})", path=path,
                                 line=yaml_line(key), field=format_loc(loc + (k,)))
            if k is not None:
                seen[k] = yaml_line(key)
            check_duplicate_keys(value, path, loc + ((k if k is not None else "?"),), seen_nodes)
    elif isinstance(node, yaml.SequenceNode):
        for i, item in enumerate(node.value):
            check_duplicate_keys(item, path, loc + (i,), seen_nodes)


def load_yaml_mapping(text: str, path: str, *, what: str, expected: str,
                      loader: Optional[type] = None) -> tuple:
    """``(data, root node)`` of a one-document YAML text that must be a mapping. Every YAML
    problem (unprintable characters, syntax, duplicate keys, empty file, not a mapping) is an
    :class:`InputError` naming ``path`` and, where YAML knows it, the line. ``what`` names the
    kind of file and ``expected`` its keys, for the messages."""
    import yaml
    loader = loader or yaml.SafeLoader
    try:
        check_yaml_text(text, path, loader)  # nesting bounded before the recursive composer sees it
    except yaml.YAMLError as e:
        raise InputError(f"malformed YAML: {e}", path=path) from None
    try:
        # The reader rejects unprintable characters as soon as it is made: inside the try.
        yaml_loader = loader(text)
    except yaml.YAMLError as e:
        raise InputError(f"malformed YAML: {e}", path=path) from None
    try:
        try:
            root = yaml_loader.get_single_node()
            if root is None:
                raise InputError(f"the {what} is empty (expected {expected})", path=path, line=1)
            check_yaml_tree(root, path)  # aliases expand to a bounded document (no alias bomb)
            check_duplicate_keys(root, path)
            data = yaml_loader.construct_document(root)
        except yaml.MarkedYAMLError as e:
            mark = e.problem_mark or e.context_mark
            problem = " ".join(str(x) for x in (e.context, e.problem) if x)
            raise InputError(f"malformed YAML: {problem}", path=path,
                             line=None if mark is None else mark.line + 1) from None
        except yaml.YAMLError as e:
            raise InputError(f"malformed YAML: {e}", path=path) from None
    finally:
        yaml_loader.dispose()
    if not isinstance(data, dict):
        raise InputError(f"expected a mapping of {expected}; got {type(data).__name__}",
                         path=path, line=yaml_line(root))
    return data, root


def csv_cells(line: str, path: Optional[str], number: Optional[int]) -> list:
    """The cells of one CSV line (stripped); a malformed line (e.g. a cell over the csv module's
    field limit) is one :class:`InputError` naming the line."""
    import csv
    try:
        return [c.strip() for c in next(csv.reader([line]))]
    except csv.Error as e:
        raise InputError(f"malformed CSV: {e}", path=path, line=number, field="row") from None
    except StopIteration:
        return []


# --------------------------------------------------------------------------------------------
# Signals: a phase that must finish (writing, publishing) defers Ctrl-C/SIGTERM to its end

class _Signals:
    def __init__(self):
        self.received: list = []
        self.depth = 0


_signals = _Signals()


def record_signal(signum: int) -> None:
    """Note that ``signum`` came (the command line's SIGINT/SIGTERM handler, before it raises
    KeyboardInterrupt): :func:`signals_received` lists it."""
    _signals.received.append(signum)


def signals_received() -> list:
    """The signals (numbers) received since the process started while a deferring phase ran or a
    soft handler was installed (:func:`signals_deferred`, :func:`soft_interrupts`)."""
    return list(_signals.received)


@__import__("contextlib").contextmanager
def signals_deferred(raise_at_end: bool = True):
    """Within: SIGINT and SIGTERM are recorded, not raised, so that what is being written is
    finished whole; at the end, when one came, :class:`KeyboardInterrupt` is raised (the caller says
    what was kept; ``raise_at_end=False``: the caller looks at :func:`signals_received`). Nested uses
    defer to the outermost. Outside the main thread: no effect."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    if _signals.depth:
        _signals.depth += 1
        try:
            yield
        finally:
            _signals.depth -= 1
        return
    before = len(_signals.received)

    def record(signum, frame):
        _signals.received.append(signum)

    old = {s: signal.signal(s, record) for s in (signal.SIGINT, signal.SIGTERM)}
    _signals.depth = 1
    try:
        yield
    finally:
        _signals.depth = 0
        for s, h in old.items():
            signal.signal(s, h)
    if raise_at_end and len(_signals.received) > before:
        raise KeyboardInterrupt
