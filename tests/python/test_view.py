"""`pathopt view`: the offline HTML page of a result folder, its figures' data, bad input, and a
real browser (headless Chromium, installed by scripts/bootstrap.sh) rendering it."""
import json
import re
import shutil
import subprocess

import numpy as np
import pytest

import pathopt
from cli_checks import assert_one_line_error
from result_folders import COMMON_DAMAGES, damage_result_folder, drop_manifest
from pathopt.optimize import optimize_path, write_results
from pathopt.view import (FRAMES, _load_set, figure_3d, figure_motion, figure_segments, header_rows, joint_origins,
                          markdown_to_html, view, view_html)


@pytest.fixture(scope="module")
def result_dir(tmp_path_factory):
    """Four set-1 targets on irb140 (axis speeds: timed, trajectory.csv), a tiny L-BFGS run."""
    tmp = tmp_path_factory.mktemp("view")
    q = np.asarray(pathopt.default_targets())[:4]
    run = optimize_path(pathopt.robot("irb140"), q, method="nlopt:LD_LBFGS", maxeval=40, coarse_density=0,
                        global_starts=0, nodes=3, density=8)
    folder = write_results(run, tmp / "result")
    assert (folder / "trajectory.csv").is_file()
    return folder


@pytest.fixture(scope="module")
def page(result_dir, tmp_path_factory):
    out = tmp_path_factory.mktemp("page") / "view.html"
    assert view(result_dir, out) == out
    return out


def _plotly_js() -> str:
    from plotly.offline import get_plotlyjs
    return get_plotlyjs()


def test_page_is_self_contained(page):
    text = page.read_text(encoding="utf-8")
    js = _plotly_js()
    assert js in text  # plotly's bundle embedded
    rest = text.replace(js, "")
    assert not re.search(r"<script[^>]*\bsrc\s*=", rest, re.I)  # no script loaded from anywhere
    assert not re.search(r"<link\b", rest, re.I)
    assert not re.search(r"https?://", rest), re.search(r".{40}https?://.{40}", rest).group(0)
    assert rest.count("Plotly.newPlot(") == 3  # 3D paths, joints, segments


def test_header_table_against_movej(result_dir):
    s = _load_set(result_dir)
    summ = json.loads((result_dir / "summary.json").read_text())
    rows = {r[0]: r for r in header_rows(s)}
    assert list(rows) == ["MoveJ (linear)", "cubic", "quintic", "optimised"]
    movej_len, movej_t = summ["baselines"]["linear"]["total_m"], summ["movej_time_s"]
    assert rows["MoveJ (linear)"][1:5] == [movej_len, 1.0, summ["baselines"]["linear"]["cycle_time_s"],
                                           summ["baselines"]["linear"]["cycle_time_s"] / movej_t]
    assert rows["optimised"][1] == summ["length_m"]
    assert rows["optimised"][2] == pytest.approx(summ["length_m"] / movej_len, rel=1e-12)
    assert rows["optimised"][4] == pytest.approx(summ["cycle_time_s"] / movej_t, rel=1e-12)
    assert rows["cubic"][3] == summ["baselines"]["cubic"]["cycle_time_s"]


def test_joint_origins_end_at_the_tcp_and_start_at_the_base():
    arm = pathopt.robot("irb140")
    Q = np.radians(np.asarray(pathopt.default_targets())[:3])
    O = joint_origins(arm, Q)
    assert O.shape == (3, arm.dof + 1, 3)
    np.testing.assert_allclose(O[:, 0], 0.0)
    np.testing.assert_allclose(O[:, -1], arm.tcp_positions(np.ascontiguousarray(Q)), atol=1e-12)
    from pathopt.results import joint_origins as _joint_origins
    np.testing.assert_allclose(O[1], _joint_origins(arm, Q[1]), atol=1e-12)


def test_3d_paths_and_the_arm_along_the_timed_path(result_dir):
    s = _load_set(result_dir)
    fig = figure_3d(s)
    names = [tr.name for tr in fig.data]
    assert any(n.startswith("MoveJ (linear): ") for n in names)
    assert any(n.startswith("cubic: ") for n in names) and any(n.startswith("optimised: ") for n in names)
    by = {n.split(":")[0]: tr for n, tr in zip(names, fig.data)}
    T = np.asarray(s.robot.tcp_positions(s.targets_rad))
    # every drawn path runs from the first target to the last
    for name in ("MoveJ (linear)", "cubic", "optimised"):
        tr = by[name]
        np.testing.assert_allclose([tr.x[0], tr.y[0], tr.z[0]], T[0], atol=1e-9)
        np.testing.assert_allclose([tr.x[-1], tr.y[-1], tr.z[-1]], T[-1], atol=1e-9)
    # the MoveJ path is the straight joint line: its midpoint of segment 1 is FK of the mean joint angles
    mid = np.asarray(s.robot.tcp_positions(np.ascontiguousarray(s.targets_rad[:2].mean(axis=0)[None])))[0]
    tr = by["MoveJ (linear)"]
    np.testing.assert_allclose([tr.x[60], tr.y[60], tr.z[60]], mid, atol=1e-9)
    # frames: the arm at evenly spaced instants of trajectory.csv, from the first target to the last
    assert len(fig.frames) == FRAMES and len(fig.layout.sliders[0].steps) == FRAMES
    arr = np.loadtxt(result_dir / "trajectory.csv", delimiter=",", skiprows=1)
    first, last = fig.frames[0].data[0], fig.frames[-1].data[0]
    np.testing.assert_allclose([first.x[-1], first.y[-1], first.z[-1]], T[0], atol=1e-9)
    np.testing.assert_allclose([last.x[-1], last.y[-1], last.z[-1]], T[-1], atol=1e-9)
    k = FRAMES // 2
    t = np.linspace(arr[0, 0], arr[-1, 0], FRAMES)[k]
    q = np.radians([np.interp(t, arr[:, 0], arr[:, 1 + j]) for j in range(s.robot.dof)])
    np.testing.assert_allclose(np.column_stack([fig.frames[k].data[0].x, fig.frames[k].data[0].y,
                                                fig.frames[k].data[0].z]), joint_origins(s.robot, q)[0], atol=1e-9)
    assert fig.layout.sliders[0].steps[-1].label == f"{arr[-1, 0]:.2f} s"


def test_motion_against_the_limits(result_dir):
    s = _load_set(result_dir)
    summ = json.loads((result_dir / "summary.json").read_text())
    fig = figure_motion(s)
    n = s.robot.dof
    limits = [tr for tr in fig.data if tr.name == "limits"]
    assert len(limits) == 3 * 2 * n  # angle, speed, acceleration; lower and upper; every joint
    got = sorted({round(float(tr.y[0]), 9) for tr in limits})
    want = set(np.round(np.degrees(s.robot.lower), 9)) | set(np.round(np.degrees(s.robot.upper), 9))
    for key in ("max_velocity_deg_s", "max_acceleration_deg_s2"):
        want |= {round(v, 9) for v in summ[key]} | {round(-v, 9) for v in summ[key]}
    assert set(got) == want
    curves = [tr for tr in fig.data if tr.name.startswith("optimised")]
    assert len(curves) == 3 * n
    assert float(curves[0].x[-1]) == pytest.approx(summ["cycle_time_s"], rel=1e-6)
    movej = [tr for tr in fig.data if tr.name.startswith("MoveJ's time")]
    assert movej and float(movej[0].x[0]) == summ["movej_time_s"]


def test_segments_figure(result_dir):
    s = _load_set(result_dir)
    summ = json.loads((result_dir / "summary.json").read_text())
    fig = figure_segments(s)
    bars = {tr.name.split(":")[0] + ("" if tr.xaxis == "x" else " time"): tr for tr in fig.data}
    np.testing.assert_allclose(bars["optimised"].y, summ["segments"])
    np.testing.assert_allclose(bars["MoveJ (linear)"].y, summ["baselines"]["linear"]["segments_m"])
    np.testing.assert_allclose(bars["optimised time"].y, summ["segment_cycle_times_s"])
    assert sum(bars["MoveJ time"].y) == pytest.approx(summ["movej_time_s"], rel=1e-9)
    assert fig.layout.legend.y > 1  # the legend above the plots, clear of the bars


def test_untimed_result_draws_along_the_path(result_dir, tmp_path):
    folder = tmp_path / "untimed"
    shutil.copytree(result_dir, folder)
    (folder / "trajectory.csv").unlink()
    (folder / "manifest.json").unlink()  # an edited (or older) folder: no manifest
    from pathopt.result_folder import manifest_optional
    with manifest_optional():  # read only when asked to (--no-manifest)
        s = _load_set(folder)
        page = view_html(folder)
    fig = figure_3d(s)
    assert fig.layout.sliders[0].steps[0].label.startswith("u ")
    motion = figure_motion(s)
    n = s.robot.dof
    assert len([tr for tr in motion.data if tr.name == "optimised"]) == n  # angles only, against u
    assert len([tr for tr in motion.data if tr.name == "limits"]) == 2 * n  # the joint limits only
    assert "<html" in page


def test_cli_view_default_and_out(result_dir, run_cli, tmp_path):
    proc = run_cli("view", result_dir, "--out", tmp_path / "v.html")
    assert proc.returncode == 0, proc.stderr
    # the tool line of the result (one tool resolution, printed by every command), then where the page is
    assert sorted(proc.stdout.strip().splitlines()) == sorted(
        ["tool tool0: TCP at [0.000, 0.000, 0.000] mm in the flange frame", f"view: {tmp_path / 'v.html'}"])
    assert (tmp_path / "v.html").read_text().startswith("<!DOCTYPE html>")
    folder = tmp_path / "copy"
    shutil.copytree(result_dir, folder)
    assert run_cli("view", folder).returncode == 0
    assert (folder / "view.html").is_file()
    assert not list(folder.glob(".view.html.*"))  # written through a temporary name


@pytest.mark.parametrize("damage, needle", [
    ("no_folder", "not a result folder (no such directory)"),
    ("no_samples", "samples.csv: missing:"),
    ("no_summary", "summary.json: missing:"),
    ("bad_summary", "summary.json:1: invalid JSON"),
    ("no_length", "summary.json: length_m: expected a number"),
    ("bad_robot", "summary.json: robot: cannot load the robot"),
    ("short_trajectory", "trajectory.csv:2: t: 1 rows ending at t = 0.0 s"),
    ("bad_trajectory_header", "trajectory.csv:1: header"),
])
def test_bad_result_folder_is_one_line_exit_2(result_dir, run_cli, tmp_path, damage, needle):
    folder = tmp_path / "result"
    shutil.copytree(result_dir, folder)
    summ = json.loads((folder / "summary.json").read_text())
    traj = (folder / "trajectory.csv").read_text().splitlines()
    if damage in COMMON_DAMAGES:
        folder = damage_result_folder(folder, damage, tmp_path)
    elif damage == "no_length":
        del summ["length_m"]
        (folder / "summary.json").write_text(json.dumps(summ))
    elif damage == "bad_robot":
        summ["robot"] = "no-such-robot"
        summ.pop("robot_spec", None)
        (folder / "summary.json").write_text(json.dumps(summ))
    elif damage == "short_trajectory":
        (folder / "trajectory.csv").write_text("\n".join(traj[:2]) + "\n")
    else:
        (folder / "trajectory.csv").write_text("\n".join(["time" + traj[0][1:]] + traj[1:]) + "\n")
    drop_manifest(folder, damage)
    proc = run_cli("view", folder, "--out", tmp_path / "v.html", "--no-manifest")
    assert_one_line_error(proc, needle)
    assert not (tmp_path / "v.html").exists()


def test_markdown_to_html_tables_and_headings():
    text = markdown_to_html("## Summary\n\nA `code` line.\n\n| a | b |\n|---|---|\n| 1 | x<y |\n\n- one\n- two")
    assert "<h3>Summary</h3>" in text and "<code>code</code>" in text
    assert "<th>a</th><th>b</th>" in text and "<td>1</td><td>x&lt;y</td>" in text
    assert "<ul><li>one</li><li>two</li></ul>" in text


# --------------------------------------------------------------------------------------------
# A real browser

def _chromium() -> str:
    exe = shutil.which("chromium") or shutil.which("chromium-browser")
    assert exe, "chromium is not installed: scripts/bootstrap.sh installs Debian's chromium"
    return exe


def _browser(*args, url):
    # No network at all: every host name resolves to nothing, so the page must be self-contained.
    cmd = [_chromium(), "--headless", "--disable-gpu", "--no-sandbox", "--hide-scrollbars", "--mute-audio",
           "--no-first-run", "--host-resolver-rules=MAP * ~NOTFOUND", "--virtual-time-budget=15000", *args, url]
    return subprocess.run(cmd, capture_output=True, text=True, timeout=240)


def test_chromium_renders_the_page(page, tmp_path):
    url = page.resolve().as_uri()
    dom = _browser("--dump-dom", url=url)
    assert dom.returncode == 0, dom.stderr[-2000:]
    html = re.sub(r"<script\b.*?</script>", "", dom.stdout, flags=re.S)  # the DOM the scripts built
    assert len(html) < len(dom.stdout) // 10
    assert html.count('class="main-svg"') >= 3  # plotly drew its SVG layers for every figure
    assert 'class="gl-container"' in html  # the 3D scene has its WebGL canvas
    assert "WebGL is not supported" not in html
    assert "slider-container" in html  # the time slider of the arm
    png = tmp_path / "shot.png"
    shot = _browser(f"--screenshot={png}", "--window-size=1280,1800", url=url)
    assert shot.returncode == 0 and png.is_file(), shot.stderr[-2000:]
    import matplotlib.image as mpimg
    img = mpimg.imread(str(png))[..., :3]
    assert img.shape[:2] == (1800, 1280)
    colours = np.unique((img * 255).round().astype(np.uint8).reshape(-1, 3), axis=0)
    assert len(colours) > 200, len(colours)  # text, lines, the shaded 3D scene: not a blank page
    white = np.all(img > 0.98, axis=-1).mean()
    assert white < 0.9, white
    # the 3D scene (plotly's grey-blue background) fills a block in the upper part of the page
    scene_bg = np.all(np.abs(img - np.array([229, 236, 246]) / 255) < 0.02, axis=-1)
    assert scene_bg[300:900].mean() > 0.05


def test_joint_origins_follow_the_chain_for_dh_and_urdf_robots(tmp_path, run_cli):
    from pathlib import Path
    from pathopt import _core
    Q = np.ascontiguousarray(np.asarray(pathopt.default_targets())[:4])
    # Standard DH: the frame after joint k is the TCP of the table cut after row k (an independent FK).
    arm = pathopt.robot("irb140-paper")
    O = joint_origins(arm, Q)
    for k in range(1, arm.dof):
        sub = _core.Robot("cut", arm.convention, list(arm.joints)[:k], np.asarray(arm.lower)[:k],
                          np.asarray(arm.upper)[:k])
        np.testing.assert_allclose(O[:, k], sub.tcp_positions(np.ascontiguousarray(Q[:, :k])), atol=1e-12)
    # A URDF robot has no DH table: its arm is drawn along its chain, ending at its TCP, and its view works.
    urdf = pathopt.robot(str(Path(pathopt.__file__).parent / "data" / "irb140.urdf"))
    Ou = joint_origins(urdf, Q)
    assert Ou.shape == (4, urdf.dof + 1, 3)
    np.testing.assert_allclose(Ou[:, -1], urdf.tcp_positions(Q), atol=1e-12)
    np.testing.assert_allclose(Ou[:, -1], pathopt.robot("irb140").tcp_positions(Q), atol=1e-9)
    # A result of a URDF robot (and a tool) records how the robot was loaded; its view draws that robot.
    urdf_file = Path(pathopt.__file__).parent / "data" / "irb140.urdf"
    targets = tmp_path / "t.csv"
    targets.write_text("q1,q2,q3,q4,q5,q6\n" + "\n".join(",".join(repr(float(v)) for v in np.degrees(row))
                                                      for row in Q) + "\n")
    proc = run_cli("optimize", targets, "--robot", urdf_file, "--tool", "0,0,150", "--maxeval", "200",
                   "--nodes", "3", "--density", "8", "--out", tmp_path / "urdf")
    assert proc.returncode == 0, proc.stderr
    summary = json.loads((tmp_path / "urdf" / "summary.json").read_text())
    assert summary["robot_spec"] == str(urdf_file) and summary["tool"]["xyz_mm"] == [0.0, 0.0, 150.0]
    s = _load_set(tmp_path / "urdf")
    tcp = s.robot.tcp_positions(Q)
    np.testing.assert_allclose(tcp, pathopt.robot(str(urdf_file), tool=(0, 0, 0.15)).tcp_positions(Q), atol=1e-12)
    page = pathopt.view(tmp_path / "urdf")
    assert page.exists() and page.stat().st_size > 1_000_000
