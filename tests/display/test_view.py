"""``strongarm animate`` / ``strongarm report``: GIF frames, offline HTML in Chromium, bad input.

The browser tests drive Debian's ``/usr/bin/chromium`` with Playwright (installed by
``scripts/install-browser.sh`` and the ``test`` extra). Without them the browser tests
are skipped, except under CI (``CI`` set), where they fail.
"""

from __future__ import annotations

import copy
import io
import json
import os
import shutil
from pathlib import Path

import numpy as np
import pytest
from locations import DATA as DATA_DIR
from locations import EXAMPLES

from strongarm import cli
from strongarm.display.animation import animate, arm_geometry
from strongarm.display.report import write_report

DATA = DATA_DIR / "t1_result.json"
PLANAR3 = EXAMPLES / "planar3.urdf"
CHROMIUM = "/usr/bin/chromium"
CHROMIUM_ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic",
                 "--no-first-run", "--disable-background-networking",
                 "--disable-component-update", "--disable-sync"]
ARM_BLUE = (31, 119, 180)  # matplotlib tab:blue, the arm in the GIF
PAYLOAD_PURPLE = (148, 103, 189)  # tab:purple


# ------------------------------------------------------------------ fixtures
@pytest.fixture(scope="module")
def t1() -> dict:
    with open(DATA) as f:
        return json.load(f)


@pytest.fixture
def result_file(tmp_path: Path) -> Path:
    path = tmp_path / "t1.json"
    shutil.copy(DATA, path)
    return path


def _bangbang(t1: dict) -> dict:
    """A stand-in Bang-bang result: the smooth path 20 % faster, torques saturated."""
    lo, hi = t1["limits"]["lower"], t1["limits"]["upper"]
    tau = np.clip(1.5 * np.asarray(t1["tau"]), lo, hi)
    return {"success": True, "duration": 0.8 * t1["duration"],
            "t": [0.8 * v for v in t1["t"]], "q": t1["q"], "tau": tau.tolist(),
            "switch_times": [0.1, 0.3]}


def _frames(path: Path) -> list[np.ndarray]:
    from PIL import Image, ImageSequence

    with Image.open(path) as im:
        return [np.asarray(f.convert("RGB")).copy() for f in ImageSequence.Iterator(im)]


def _near(img: np.ndarray, rgb: tuple[int, int, int], tol: float = 40.0) -> int:
    """Number of pixels within ``tol`` (RGB distance) of a colour."""
    d = np.linalg.norm(img.astype(float) - np.asarray(rgb, float), axis=-1)
    return int(np.count_nonzero(d < tol))


def _leftovers(d: Path) -> list[str]:
    return sorted(p.name for p in d.iterdir() if p.name.startswith(".tmp-"))


# ------------------------------------------------------------------ GIF
def test_animate_cli_writes_gif_whose_frames_move_the_arm(result_file, tmp_path, capsys):
    gif = tmp_path / "arm.gif"
    assert cli.main(["animate", str(result_file), "--out", str(gif), "--fps", "8"]) == 0
    assert "arm.gif" in capsys.readouterr().out
    frames = _frames(gif)
    assert len(frames) >= 10  # T = 0.76 s plays in >= 2 s
    first, mid, last = frames[0], frames[len(frames) // 2], frames[-1]
    assert first.shape == mid.shape and first.shape[0] > 200 and first.shape[1] > 400
    for f in (first, mid, last):
        background = np.all(f > 245, axis=-1).mean()
        assert 0.3 < background < 0.97  # mostly white, but something is drawn
        assert _near(f, ARM_BLUE) > 150  # the arm itself
    # the arm moves: the frames differ, and the blue pixels sit in different places
    assert np.mean(np.any(first != mid, axis=-1)) > 0.005
    assert np.mean(np.any(mid != last, axis=-1)) > 0.005
    blue = [np.linalg.norm(f.astype(float) - ARM_BLUE, axis=-1) < 40 for f in (first, last)]
    assert np.count_nonzero(blue[0] ^ blue[1]) > 100
    assert _leftovers(tmp_path) == []
    mask = os.umask(0o022)
    os.umask(mask)
    assert gif.stat().st_mode & 0o777 == 0o666 & ~mask  # not mkstemp's 0600


def test_animate_marks_payload_of_a_planar_arm(t1, tmp_path):
    data = copy.deepcopy(t1)
    data["robot"]["payload"] = {"mass_kg": 0.2, "offset_m": [0.05, 0.0, 0.0], "frame": "tip"}
    geo = arm_geometry(data)
    # payload 5 cm beyond the tip, along the last link
    assert np.allclose(np.linalg.norm(geo.payload - geo.points[:, -1], axis=1), 0.05)
    # forward kinematics: cumulative angles from the x axis
    q = np.asarray(data["q"])
    tip_x = 0.25 * np.cos(q[:, 0]) + 0.286 * np.cos(q[:, 0] + q[:, 1])
    assert np.allclose(geo.points[:, -1, 0], tip_x)
    gif = tmp_path / "pay.gif"
    animate(data, str(gif), fps=5, duration_s=0.6)
    frames = _frames(gif)
    assert len(frames) == 4
    assert all(_near(f, PAYLOAD_PURPLE, 30) > 40 for f in frames)
    no_pay = tmp_path / "nopay.gif"
    animate(t1, str(no_pay), fps=5, duration_s=0.6)
    assert _near(_frames(no_pay)[0], PAYLOAD_PURPLE, 30) < 5


def test_animate_urdf_arm_in_a_projection(tmp_path):
    from strongarm.model.robots import URDFRobot

    robot = URDFRobot(PLANAR3, gravity=[0.0, -9.81, 0.0])
    t = np.linspace(0.0, 1.0, 21)
    q = np.outer(t, [1.2, -0.8, 0.5][: robot.dof])
    data = {"robot": robot.describe(), "t": t.tolist(), "q": q.tolist(),
            "tau": np.zeros_like(q).tolist(), "task": {"name": "demo"},
            "limits": {"lower": [-5.0] * robot.dof, "upper": [5.0] * robot.dof}}
    assert "links" not in data["robot"]
    geo = arm_geometry(data, "xy")
    want = robot.joint_positions(q)[:, :, :2]
    assert np.allclose(geo.points[:, 1:], want) and np.allclose(geo.points[:, 0], 0.0)
    assert np.allclose(arm_geometry(data, "xz").points[:, :, 1], 0.0)  # planar arm, z = 0
    gif = tmp_path / "urdf.gif"
    animate(data, str(gif), fps=5, duration_s=0.6, projection="xy")
    frames = _frames(gif)
    assert len(frames) == 4 and np.any(frames[0] != frames[-1])
    assert _near(frames[-1], ARM_BLUE) > 100
    with pytest.raises(ValueError, match="projection must be one of"):
        arm_geometry(data, "zx")
    data["robot"]["urdf"] = str(tmp_path / "gone.urdf")
    with pytest.raises(ValueError, match="does not exist"):
        arm_geometry(data)


def test_animate_mp4_without_ffmpeg_is_a_clear_error(t1, tmp_path, monkeypatch):
    from matplotlib import animation

    monkeypatch.setattr(animation.writers, "is_available", lambda name: False)
    out = tmp_path / "arm.mp4"
    with pytest.raises(ValueError, match=r"\.mp4 format needs ffmpeg"):
        animate(t1, str(out))
    with pytest.raises(ValueError, match="unsupported animation format '.avi'"):
        animate(t1, str(tmp_path / "arm.avi"))
    assert list(tmp_path.iterdir()) == []


# ------------------------------------------------------------------ bad input (CLI)
def _bad_inputs(tmp_path: Path, result_file: Path) -> list[tuple[list[str], str]]:
    bad_json = tmp_path / "bad.json"
    bad_json.write_text("{not json")
    array_json = tmp_path / "array.json"
    array_json.write_text("[1, 2]")
    empty = tmp_path / "empty.json"
    empty.write_text(json.dumps({"success": False, "t": [], "q": []}))
    r = str(result_file)
    cases = []
    for cmd, out in (("animate", "o.gif"), ("report", "o.html")):
        o = str(tmp_path / out)
        cases += [
            ([cmd, str(tmp_path / "missing.json"), "--out", o], "RESULT: file .* does not exist"),
            ([cmd, str(bad_json), "--out", o], "RESULT: .* is not valid JSON"),
            ([cmd, str(array_json), "--out", o], "RESULT: .* does not hold a JSON object"),
            ([cmd, str(empty), "--out", o], "RESULT: result has no trajectory samples"),
            ([cmd, r, "--out", str(tmp_path / "o.txt")], "--out: file name must end with"),
            ([cmd, r, "--out", str(tmp_path / "nodir" / out)], "--out: directory .* does not"),
        ]
    o = str(tmp_path / "o.html")
    cases += [
        (["report", r, "--out", o, "--bangbang", str(tmp_path / "nobb.json")],
         "--bangbang: file .* does not exist"),
        (["report", r, "--out", o, "--bangbang", str(bad_json)], "--bangbang: .* not valid JSON"),
        (["report", r, "--out", o, "--bangbang", str(empty)], "--bangbang: result has no"),
        (["animate", r, "--out", str(tmp_path / "o.gif"), "--fps", "0"], "--fps must be in"),
        (["animate", r, "--out", str(tmp_path / "o.gif"), "--duration", "-1"],
         r"--duration must be in \(0, 600\] s"),
    ]
    return cases


def test_cli_bad_input_exits_2_and_writes_nothing(tmp_path, result_file, capsys):
    parser = cli.build_parser()
    for argv, pattern in _bad_inputs(tmp_path, result_file):
        before = sorted(p.name for p in tmp_path.iterdir())
        args = parser.parse_args(argv)
        with pytest.raises(ValueError, match=pattern):
            args.func(args)
        assert cli.main(argv) == cli.EXIT_BAD_INPUT, argv
        err = capsys.readouterr().err
        assert f"strongarm {argv[0]}: error:" in err
        assert sorted(p.name for p in tmp_path.iterdir()) == before, argv  # nothing written


def test_cli_bad_choice_and_bangbang_shape(tmp_path, result_file, t1, capsys):
    try:  # argparse's usage error: exit code 2, whether main returns it or exits
        code = cli.main(["animate", str(result_file), "--out", str(tmp_path / "a.gif"),
                         "--projection", "zz"])
    except SystemExit as exc:
        code = exc.code
    assert code == 2
    assert "invalid choice: 'zz'" in capsys.readouterr().err
    assert not (tmp_path / "a.gif").exists()
    bb = _bangbang(t1)
    bb["q"] = [row[:1] for row in bb["q"]]
    bb_path = tmp_path / "bb.json"
    bb_path.write_text(json.dumps(bb))
    out = tmp_path / "r.html"
    assert cli.main(["report", str(result_file), "--out", str(out), "--bangbang",
                     str(bb_path)]) == 2
    assert "--bangbang: field 'tau' has 2 columns, the others 1" in capsys.readouterr().err
    assert not out.exists() and _leftovers(tmp_path) == []


# ------------------------------------------------------------------ report, static
def test_report_is_one_offline_file(t1, tmp_path):
    out = tmp_path / "r.html"
    write_report(t1, str(out), bangbang=_bangbang(t1))
    text = out.read_text(encoding="utf-8")
    assert text.startswith("<!DOCTYPE html>")
    assert "default-src 'none'" in text  # CSP: the page may load nothing
    low = text.lower()
    for needle in ("http://", "https://", "src=", "@import", "url(", "//cdn"):
        assert needle not in low, needle
    for section in ('id="summary"', 'id="task"', 'id="limits"', 'id="plot-q"',
                    'id="plot-qd"', 'id="plot-qdd"', 'id="plot-tau"', 'id="anim"',
                    'id="compare"', 'id="cmp-tau"'):
        assert section in text
    assert "0.75924 s" in text and "T / T_opt" in text and "1.25" in text
    assert "100 tried, 11 converged, 11 feasible" in text
    assert _leftovers(tmp_path) == []
    # with only the cached time-optimal duration: the comparison table, no plots
    data = dict(t1, time_optimal_duration=0.7, time_optimal_ratio=t1["duration"] / 0.7)
    write_report(data, str(out))
    text = out.read_text(encoding="utf-8")
    assert 'id="compare"' in text and 'id="cmp-tau"' not in text
    # no time-optimal information: no comparison section
    write_report(t1, str(out))
    assert 'id="compare"' not in out.read_text(encoding="utf-8")
    with pytest.raises(ValueError, match="no trajectory samples"):
        write_report({"t": [], "q": []}, str(tmp_path / "x.html"))
    assert not (tmp_path / "x.html").exists()


# ------------------------------------------------------------------ report, in Chromium
def _need_browser():
    """Playwright's sync API, or skip (fail under CI) when it or Chromium is missing."""
    reason = None
    try:
        from playwright.sync_api import sync_playwright
    except ImportError:
        sync_playwright = None
        reason = "playwright is not installed (pip install -e '.[test]')"
    if reason is None and not os.access(CHROMIUM, os.X_OK):
        reason = f"{CHROMIUM} is missing (run scripts/install-browser.sh)"
    if reason is not None:
        if os.environ.get("CI"):
            pytest.fail(f"browser test cannot run under CI: {reason}")
        pytest.skip(reason)
    return sync_playwright


@pytest.fixture(scope="module")
def browser():
    sync_playwright = _need_browser()
    with sync_playwright() as p:
        b = p.chromium.launch(executable_path=CHROMIUM, args=CHROMIUM_ARGS)
        try:
            yield b
        finally:
            b.close()


def _colours(png: bytes) -> int:
    from PIL import Image

    with Image.open(io.BytesIO(png)) as im:
        return len(im.convert("RGB").getcolors(maxcolors=1 << 20) or [])


def _open(browser, path: Path):
    page = browser.new_page(viewport={"width": 1000, "height": 900})
    log = {"errors": [], "requests": []}
    page.on("console", lambda m: log["errors"].append(m.text) if m.type == "error" else None)
    page.on("pageerror", lambda e: log["errors"].append(str(e)))
    page.on("request", lambda r: log["requests"].append(r.url))
    page.goto(path.resolve().as_uri())
    page.wait_for_function("window.strongarmReport !== undefined", timeout=5000)
    return page, log


def test_report_in_chromium_draws_plots_and_animates(browser, t1, tmp_path):
    out = tmp_path / "report.html"
    write_report(t1, str(out), bangbang=_bangbang(t1))
    page, log = _open(browser, out)
    try:
        assert page.evaluate("window.strongarmReport") == {"plots": 6, "animation": True}
        # every plot canvas is drawn (not blank)
        for pid in ("plot-q", "plot-qd", "plot-qdd", "plot-tau", "cmp-q", "cmp-tau"):
            shot = page.locator(f"#{pid} canvas").screenshot()
            assert _colours(shot) > 20, pid
            shot_path = tmp_path / f"{pid}.png"
            shot_path.write_bytes(shot)
        # hover read-out
        page.locator("#plot-tau canvas").hover()
        readout = page.locator("#plot-tau .readout").inner_text()
        assert "t = " in readout and "joint1" in readout and "N·m" in readout
        # the animation advances by itself
        anim = page.locator("#anim")
        # from t = 0: at T the animation holds for 0.8 s before it loops, so two looks
        # 0.4 s apart there (a slow page load) would both see T (a CI run did)
        page.evaluate("window.strongarmAnimation.t = 0")
        a0 = page.evaluate("window.strongarmAnimation")
        shot0 = anim.screenshot()
        page.wait_for_timeout(400)
        shot1 = anim.screenshot()
        a1 = page.evaluate("window.strongarmAnimation")
        assert a0["playing"] and a1["frames"] > a0["frames"] + 5
        assert a1["t"] > a0["t"]
        assert shot0 != shot1 and _colours(shot1) > 20
        # pause: it stops; a click on a plot moves it to that time
        page.click("#anim-play")
        t_paused = page.evaluate("window.strongarmAnimation.t")
        page.wait_for_timeout(250)
        assert page.evaluate("window.strongarmAnimation.t") == t_paused
        box = page.locator("#plot-q canvas").bounding_box()
        page.locator("#plot-q canvas").click(position={"x": box["width"] - 20,
                                                       "y": box["height"] / 2})
        assert page.evaluate("window.strongarmAnimation.t") > 0.6
        page.click("#anim-play")
        page.wait_for_timeout(150)
        assert page.evaluate("window.strongarmAnimation.playing") is True
        # offline: the only request is the file itself, and nothing went wrong
        assert log["errors"] == []
        assert log["requests"] == [out.resolve().as_uri()]
    finally:
        page.close()


def test_report_in_chromium_without_arm_geometry(browser, t1, tmp_path):
    data = copy.deepcopy(t1)
    evil = "</script><!-- <b>&amp;"
    data["robot"] = {"name": "mystery" + evil, "joint_names": ["a" + evil, "b"]}
    data["task"]["name"] = evil
    out = tmp_path / "r.html"
    write_report(data, str(out))
    text = out.read_text(encoding="utf-8")
    assert text.count("</script>") == 2 and "<!--" not in text  # the data and the code
    page, log = _open(browser, out)
    try:
        assert page.evaluate("window.strongarmReport") == {"plots": 4, "animation": False}
        assert "cannot be drawn" in page.locator("#anim-missing").inner_text()
        assert evil in page.locator("h1").inner_text()  # shown as text, not markup
        legend = page.locator("#plot-q .legend").inner_text()
        assert "a" + evil in legend
        assert _colours(page.locator("#plot-qd canvas").screenshot()) > 20
        assert log["errors"] == [] and log["requests"] == [out.resolve().as_uri()]
    finally:
        page.close()
