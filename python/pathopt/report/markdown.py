"""report.md (and report.html through :func:`pathopt.view.study_html`) from a results folder."""
from __future__ import annotations

import os
from pathlib import Path
from typing import Dict, List, Sequence, Union

from pathopt._io import atomic_write
from pathopt.report.figures import (
    figure_convergence,
    figure_joints,
    figure_lengthtime,
    figure_motion,
    figure_paths_3d,
    figure_segments,
)
from pathopt.report.tables import (
    Table,
    beats_cubic_table,
    clearance_table,
    history_table,
    joints_table,
    markdown_table,
    segment_table,
    segment_times_table,
    set_table,
    setting,
    settings_table,
    summary_markdown,
    summary_table,
    tasks_table,
    totals_table,
)
from pathopt.results import SetResult, TaskResult, load_results, method_groups, slug


def _methods_sentence(s: SetResult) -> str:
    groups = method_groups(s)
    def one(m: str, ts: List[TaskResult]) -> str:
        bits = [setting(ts, "method") or "?", f"{setting(ts, 'nodes')} nodes per segment",
                f"density {setting(ts, 'density')}"]
        if setting(ts, "time_budget"):
            bits.append(f"time budget {setting(ts, 'time_budget')}")
        seeds = [str(t.summary.get("seed", "?")) for t in ts]
        bits.append(f"seed{'s' if len(seeds) > 1 else ''} {', '.join(seeds)}")
        return f"`{m}` ({', '.join(bits)})"
    return (f"{len(groups)} method(s), {len(s.tasks)} task(s): " + "; ".join(one(m, ts) for m, ts in groups) + ".")


def _section_for_set(s: SetResult, tables: List[Table], figs: Dict[str, List[Path]], out: Path) -> str:
    parts = [f"## {s.name}\n"]
    robot = s.first.get("robot", "?")
    nt = len(s.targets_rad) if s.targets_rad is not None else "?"
    parts.append(f"Robot `{robot}`, {nt} targets, {_methods_sentence(s)}")
    if s.robot_error:
        parts.append(f"\n(The robot could not be loaded, so no figures and no per-segment bound: {s.robot_error})")
    parts.append("")
    for tab in tables:
        parts.append(f"### {tab.title}\n")
        if tab.note:
            parts.append(tab.note + "\n")
        parts.append(markdown_table(tab))
    if figs:
        parts.append("### Figures\n")
        for kind, paths in figs.items():
            png = [p for p in paths if p.suffix == ".png"]
            if png:
                rel = png[0].relative_to(out).as_posix()
                svg = rel[:-4] + ".svg"
                parts.append(f"![{kind}, {s.name}]({rel}) ([SVG]({svg}))\n")
    return "\n".join(parts)


def write_report(out_dir: Union[str, os.PathLike], *, title: str = "pathopt results",
                 sections: Sequence[str] = (), extra_tables: Sequence[Table] = (),
                 figures: bool = True, html: bool = True) -> Path:
    """Read ``out_dir/results/<set>/<task>/``, write ``out_dir/tables/*.csv``,
    ``out_dir/figures/*.png|svg``, ``out_dir/report.md`` and (``html``) ``out_dir/report.html``;
    returns the path of report.md.

    report.md opens with the summary (per set and method, mean/min/max over the seeds) and the
    settings per method, then ``sections``, then per set the details: tables (the history of
    every task only in ``tables/history_*.csv``) and figures. report.html (:func:`pathopt.view.study_html`,
    self-contained, offline) has the same opening and per set the interactive views.

    ``sections``: Markdown put after the summary (e.g. what a study found); ``extra_tables`` are
    written to ``tables/`` too (the caller embeds them in ``sections`` if it wants them shown).
    """
    out = Path(out_dir)
    sets = load_results(out)
    tdir, fdir = out / "tables", out / "figures"
    tdir.mkdir(parents=True, exist_ok=True)
    if figures:
        fdir.mkdir(parents=True, exist_ok=True)
    for tab in extra_tables:
        atomic_write(tdir / f"{tab.name}.csv", tab.csv_text())
    md = [f"# {title}\n"]
    if sets:
        summ, sett = summary_table(sets), settings_table(sets)
        for tab in (summ, sett):
            atomic_write(tdir / f"{tab.name}.csv", tab.csv_text())
        md.append(f"## {summ.title}\n\n{summ.note}\n\n{summary_markdown(summ)}")
        md.append(f"## {sett.title}\n\n{sett.note}\n\n{markdown_table(sett)}")
    md.extend(sec.rstrip() + "\n" for sec in sections)
    opening = "\n".join(md[1:])
    if not sets:
        md.append(f"No results found under `{out / 'results'}` (expected `<set>/<task>/summary.json`).\n")
        opening += "\n" + md[-1]
    for s in sets:
        tables = [segment_table(s), set_table([s]), joints_table(s), tasks_table(s)]
        tables[1].name = f"set_{slug(s.name)}"
        tables[1].title = f"Length, cycle time and difference to the baselines, {s.name} (Table 11)"
        seg_times = segment_times_table(s)
        if seg_times.rows:
            tables.insert(1, seg_times)
        clearance = clearance_table(s)
        if clearance.rows:
            tables.append(clearance)
        for tab in tables:
            atomic_write(tdir / f"{tab.name}.csv", tab.csv_text())
        for t in s.tasks:  # CSV only: report.md is not the place for thousands of evaluations
            for tab in (history_table(t), beats_cubic_table(t, s.cubic())):
                atomic_write(tdir / f"{tab.name}.csv", tab.csv_text())
        figs: Dict[str, List[Path]] = {}
        if figures:
            stem = slug(s.name)
            for kind, prefix, fn in (("TCP paths", "paths3d", figure_paths_3d),
                                     ("convergence", "convergence", figure_convergence),
                                     ("length per segment", "segments", figure_segments),
                                     ("joint angles", "joints", figure_joints),
                                     ("joint speed and acceleration over time", "motion", figure_motion),
                                     ("length against cycle time", "lengthtime", figure_lengthtime)):
                figs[kind] = fn(s, fdir / f"{prefix}_{stem}")
        md.append(_section_for_set(s, tables, figs, out))
    if sets:
        st, tt = set_table(sets), totals_table(sets)
        for tab in (st, tt):
            atomic_write(tdir / f"{tab.name}.csv", tab.csv_text())
        md.append("## All sets\n")
        for tab in (st, tt):
            md.append(f"### {tab.title}\n")
            if tab.note:
                md.append(tab.note + "\n")
            md.append(markdown_table(tab))
    if sets:
        opening += "\n## All sets\n\n" + "\n".join(f"### {tab.title}\n\n{tab.note}\n\n{markdown_table(tab)}"
                                                for tab in (st, tt))
    report = atomic_write(out / "report.md", "\n".join(md))
    if html:
        from pathopt.view import study_html
        atomic_write(out / "report.html", study_html(title, sets, opening))
    return report
