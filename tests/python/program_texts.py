"""Test helpers for program texts: a text written as a file, the line a needle stands on."""
from pathlib import Path


def write(folder, name: str, text: str) -> Path:
    """``text`` written as ``folder/name``; the file's path."""
    f = Path(folder) / name
    f.write_text(text)
    return f


def line_of(text: str, needle: str, start: int = 1) -> int:
    """The number (1-based) of the first line of ``text`` at or after line ``start`` that holds ``needle``."""
    return next(i for i, line in enumerate(text.splitlines(), start=1) if i >= start and needle in line)
