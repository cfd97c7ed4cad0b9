"""Test helpers for damaged result folders: the damages every reader of a result folder refuses alike."""
from pathlib import Path
from typing import Optional

#: The damages :func:`damage_result_folder` makes.
COMMON_DAMAGES = ("no_folder", "no_samples", "no_summary", "bad_summary")


def damage_result_folder(folder: Path, damage: str, tmp_path: Path) -> Optional[Path]:
    """The folder to read after ``damage`` (one of :data:`COMMON_DAMAGES`) done to the result folder
    ``folder``: no folder at all (a path under ``tmp_path`` that does not exist), samples.csv or
    summary.json removed, summary.json not JSON. None (and nothing done) for any other damage."""
    if damage == "no_folder":
        return tmp_path / "absent"
    if damage == "no_samples":
        (folder / "samples.csv").unlink()
    elif damage == "no_summary":
        (folder / "summary.json").unlink()
    elif damage == "bad_summary":
        (folder / "summary.json").write_text("{not json")
    else:
        return None
    return folder


def drop_manifest(folder: Path, damage: str) -> None:
    """Remove ``folder``'s manifest.json so the structural checks run (a folder without a manifest), except
    for the damages that remove a file (the manifest would catch them first)."""
    if damage not in ("no_samples", "no_summary"):
        (folder / "manifest.json").unlink(missing_ok=True)
