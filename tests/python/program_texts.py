"""Test helpers for program texts: a text written as a file, the line a needle stands on, a zoned URScript
program."""
from pathlib import Path


def write(folder, name: str, text: str) -> Path:
    """``text`` written as ``folder/name``; the file's path."""
    f = Path(folder) / name
    f.write_text(text)
    return f


def line_of(text: str, needle: str, start: int = 1) -> int:
    """The number (1-based) of the first line of ``text`` at or after line ``start`` that holds ``needle``."""
    return next(i for i, line in enumerate(text.splitlines(), start=1) if i >= start and needle in line)


def ur_zoned_program(speed: float) -> str:
    """A URScript program of four joint moves at ``speed`` (rad/s, a=1.4), the two via targets blended
    with r=0.05, both ends fine."""
    v = f"{speed:g}"
    return ("def prog():\n"
            f"  movej([0.0, -1.6, 1.5, -1.4, -1.6, 0.0], a=1.4, v={v})\n"
            f"  movej([0.6, -1.2, 1.2, -1.5, -1.5, 0.4], a=1.4, v={v}, r=0.05)\n"
            f"  movej([1.2, -1.5, 1.6, -1.7, -1.6, 0.8], a=1.4, v={v}, r=0.05)\n"
            f"  movej([1.6, -1.1, 1.0, -1.3, -1.4, 1.0], a=1.4, v={v})\n"
            "end\n")
