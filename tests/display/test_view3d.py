"""``strongarm view`` / ``sa.view``: the plan in 3-D, one offline HTML file.

The UR5 example (pedestal scene) is solved once per session with two starts; its page is
checked as a file (size, no network URL, the data it embeds against Pinocchio and the
clearance certificate) and drawn in headless Chromium, whose WebGL runs on SwiftShader
(no GPU): the canvas is not blank, two times draw different pictures, the certificate's
closest pair is marked at its time, and in the report the 3-D view and the plots share
the time. Browser tests skip without Playwright or ``/usr/bin/chromium`` (fail under CI).
"""

from __future__ import annotations

import base64
import copy
import io
import json
import os
import re
from pathlib import Path

import numpy as np
import pytest
from locations import TESTS

import strongarm as sa
from strongarm import cli
from strongarm.display.scene3d import cluster_decimate

HERE = TESTS
EXAMPLES = HERE.parent / "examples"
T1 = HERE / "data" / "t1_result.json"
MAX_BYTES = 5_000_000
CHROMIUM = "/usr/bin/chromium"
CHROMIUM_ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--use-gl=swiftshader",
                 "--enable-unsafe-swiftshader", "--disable-quic", "--no-first-run",
                 "--disable-background-networking", "--disable-component-update",
                 "--disable-sync"]
UR5_LINKS = ("base_link", "shoulder_link", "upper_arm_link", "forearm_link", "wrist_1_link",
             "wrist_2_link", "wrist_3_link")
# a tag attribute that loads something from the network, or any src/href but data:
NETWORK = re.compile(r"<[^>]*\s(?:src|href)\s*=\s*[\"']?\s*(?:https?:|//)", re.I)
ANY_SRC = re.compile(r"<[^>]*\s(?:src|href)\s*=\s*(?![\"']?data:)", re.I)


# ------------------------------------------------------------------ fixtures
@pytest.fixture(scope="session")
def ur5_result(tmp_path_factory) -> Path:
    """The UR5 example in its pedestal scene, solved once (two starts, one worker)."""
    out = tmp_path_factory.mktemp("ur5") / "ur5.json"
    # --no-improve: the first plan, the same in every run (the NLP after it stops at a time)
    code = cli.main(["solve", str(EXAMPLES / "ur5_payload.toml"), "--starts", "2",
                     "--jobs", "1", "--no-improve", "--no-progress", "--out", str(out)])
    data = json.loads(out.read_text())
    assert code in (0, 1) and data.get("knots"), "the UR5 solve found no trajectory"
    return out


@pytest.fixture(scope="session")
def ur5_view(ur5_result, tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("ur5view") / "view.html"
    assert cli.main(["view", str(ur5_result), "--out", str(out)]) == 0
    return out


def _page_data(path: Path) -> dict:
    text = path.read_text(encoding="utf-8")
    m = re.search(r'<script type="application/json" id="sa-view3d-data">(.*?)</script>',
                  text, re.S)
    assert m, "no view data in the page"
    return json.loads(m.group(1))


def _f32(b64: str) -> np.ndarray:
    return np.frombuffer(base64.b64decode(b64), dtype="<f4")


def _leftovers(d: Path) -> list[str]:
    return sorted(p.name for p in d.iterdir() if p.name.startswith(".tmp-"))


# ------------------------------------------------------------------ the file
@pytest.mark.slow  # the UR5 solve of the session (about 15 to 40 s)
def test_ur5_view_is_one_offline_file_under_5_mb(ur5_view, ur5_result):
    size = ur5_view.stat().st_size
    assert size <= MAX_BYTES, f"{size} bytes"
    text = ur5_view.read_text(encoding="utf-8")
    assert text.startswith("<!DOCTYPE html>") and "default-src 'none'" in text
    assert not NETWORK.search(text), NETWORK.search(text).group(0)
    assert not ANY_SRC.search(text), ANY_SRC.search(text).group(0)  # nothing to load
    low = text.lower()
    assert "@import" not in low and "url(http" not in low
    assert "The MIT License" in text  # three.js's licence travels with its code
    assert _leftovers(ur5_view.parent) == []


@pytest.mark.slow  # the UR5 solve of the session (about 15 to 40 s)
def test_ur5_view_embeds_the_plan_and_its_certificate(ur5_view, ur5_result):
    from strongarm.files.plans import plan_of

    data = json.loads(ur5_result.read_text())
    page = _page_data(ur5_view)
    plan = plan_of(data)
    parts = {(p["name"], p["role"]): p for p in page["parts"]}
    for link in UR5_LINKS:
        assert parts[(link, "link")]["source"] == "visual mesh", link
    assert ("pedestal", "obstacle") in parts and ("payload", "payload") in parts
    assert page["floor"] == pytest.approx(-0.35) and page["up"] == [0.0, 0.0, 1.0]
    assert 10_000 < page["triangles"] <= 60_000 + 400 * len(page["parts"])
    # poses: the joints' origins where Pinocchio puts them (the robot's own model)
    t = np.asarray(page["t"])
    assert t[0] == 0.0 and t[-1] == pytest.approx(data["duration"], rel=1e-6)
    poses = _f32(page["poses"]).reshape(t.size, page["joints"], 7)
    q = plan.trajectory.states(np.clip(t, 0.0, plan.trajectory.duration))[0]
    origins = plan.robot.joint_positions(q)[:, :plan.robot.dof]
    np.testing.assert_allclose(poses[:, :, :3], origins, atol=2e-6)
    np.testing.assert_allclose(np.linalg.norm(poses[:, :, 3:], axis=2), 1.0, atol=1e-5)
    tip = _f32(page["tip"]).reshape(t.size, 3)
    np.testing.assert_allclose(tip, plan.robot.payload_position(q), atol=2e-6)
    # the certificate's closest pair, with its nearest points; the sampled exact
    # distances never below the certified bound
    cert = data["verification"]["clearance"]
    closest, series = page["closest"], page["clearance"]
    assert closest["pair"] == cert["pair"]
    assert closest["time_s"] == pytest.approx(cert["time_s"], rel=1e-5)
    assert closest["distance_m"] == pytest.approx(cert["sampled_min_m"], abs=1e-4)
    a, b = np.asarray(closest["points"])
    assert np.linalg.norm(a - b) == pytest.approx(closest["distance_m"], abs=1e-4)
    d = np.asarray(series["distance_m"])
    assert len(series["t"]) == d.size >= 200
    assert d.min() >= cert["clearance_m"] - 1e-6
    assert d.min() == pytest.approx(cert["sampled_min_m"], abs=5e-3)
    assert series["margin_m"] == pytest.approx(0.01)
    names = {tuple(series["pairs"][i]) for i in series["pair"]}
    assert tuple(cert["pair"]) in names


def test_cluster_decimate_thins_a_mesh_to_its_budget():
    import trimesh

    m = trimesh.creation.icosphere(subdivisions=5, radius=0.1)
    V, F = cluster_decimate(m.vertices, m.faces, 2000)
    assert 500 < len(F) <= 2000 and F.max() < len(V)
    assert np.all(np.ptp(V, axis=0) > 0.19)  # still the sphere's size
    r = np.linalg.norm(V, axis=1)
    assert r.max() <= 0.1 + 1e-9 and r.min() > 0.09
    V2, F2 = cluster_decimate(m.vertices, m.faces, 10**6)  # fits already: unchanged
    assert len(F2) == len(m.faces)


def test_urdf_arm_without_readable_visuals_gets_the_certificates_shapes(tmp_path):
    """planar3.urdf has no geometry (capsules along its links); a visual mesh that is not
    there is reported, not fatal; a document without knots is shown from its samples."""
    from strongarm.display.view3d import write_view
    from strongarm.model.robots import URDFRobot

    text = (EXAMPLES / "planar3.urdf").read_text()
    text = text.replace('<link name="link1">', '<link name="link1"><visual><geometry><mesh '
                        'filename="meshes/not_there.stl"/></geometry></visual>', 1)
    urdf = tmp_path / "p3.urdf"
    urdf.write_text(text)
    robot = URDFRobot(urdf, gravity=[0.0, -9.81, 0.0])
    t = np.linspace(0.0, 1.0, 21)
    q = np.outer(t, [1.2, -0.8, 0.5])
    data = {"robot": robot.describe(), "t": t.tolist(), "q": q.tolist(),
            "task": {"name": "demo"}}
    out = tmp_path / "p3.html"
    write_view(data, str(out))
    page = _page_data(out)
    assert not page["planar"] and page["up"] == [0.0, 1.0, 0.0]
    assert any("could not be read" in n for n in page["notes"])
    links = {p["name"]: p["source"] for p in page["parts"] if p["role"] == "link"}
    assert set(links) >= {"link1", "link2", "link3"}
    assert all(s == "certificate capsule" for s in links.values())
    assert page["clearance"] is None and page["closest"] is None
    poses = _f32(page["poses"]).reshape(len(page["t"]), 3, 7)
    np.testing.assert_allclose(poses[-1, :, :3], robot.joint_positions(q[-1])[0, :3],
                               atol=1e-6)


# ------------------------------------------------------------------ bad input
def test_view_bad_input_exits_2_naming_the_argument(tmp_path, capsys):
    t1 = json.loads(T1.read_text())
    bad_json = tmp_path / "bad.json"
    bad_json.write_text("{not json")
    empty = tmp_path / "empty.json"
    empty.write_text(json.dumps({"success": False, "t": [], "q": []}))
    gone = tmp_path / "gone.json"
    gone.write_text(json.dumps(copy.deepcopy(t1) | {"robot": {"name": "x", "urdf": str(
        tmp_path / "nothere.urdf"), "joint_names": ["a", "b"]}}))
    bad_scene = tmp_path / "scene.json"
    bad_scene.write_text(json.dumps(t1 | {"scene": {"obstacles": [{"shape": "cone"}]}}))
    r, o = str(T1), str(tmp_path / "v.html")
    cases = [
        (["view", str(tmp_path / "missing.json"), "--out", o], "RESULT: file .* does not exist"),
        (["view", str(bad_json), "--out", o], "RESULT: .* is not valid JSON"),
        (["view", str(empty), "--out", o], "RESULT: result has no trajectory samples"),
        (["view", r, "--out", str(tmp_path / "v.png")], "--out: file name must end with .html"),
        (["view", r, "--out", str(tmp_path / "no" / "v.html")], "--out: directory .* does not"),
        (["view", r, "--out", o, "--fps", "0"], r"--fps must be in \(0, 1000\]"),
        (["view", str(gone), "--out", o], "RESULT: .*URDF .* does not exist"),
        (["view", str(bad_scene), "--out", o], "RESULT: field 'scene': obstacles\\[1\\]"),
    ]
    for argv, pattern in cases:
        before = sorted(p.name for p in tmp_path.iterdir())
        assert cli.main(argv) == cli.EXIT_BAD_INPUT, argv
        err = capsys.readouterr().err
        assert "strongarm view: error:" in err and re.search(pattern, err), (argv, err)
        assert sorted(p.name for p in tmp_path.iterdir()) == before, argv  # nothing written


def test_sa_view_of_a_planar_result_in_a_scene(tmp_path):
    data = json.loads(T1.read_text())
    data["scene"] = {"margin_m": 0.01, "width_m": 0.02, "obstacles": [
        {"shape": "sphere", "center": [0.3, 0.2], "radius": 0.05, "name": "post"}]}
    src = tmp_path / "t1.json"
    src.write_text(json.dumps(data))
    out = tmp_path / "t1.html"
    assert sa.view(sa.load_result(str(src)), str(out)) == str(out)
    page = _page_data(out)
    assert page["planar"] and page["up"] == [0.0, 1.0, 0.0]
    assert {p["name"] for p in page["parts"]} >= {"link1", "link2", "post", "base"}
    series = page["clearance"]
    assert series["pairs"] and min(series["distance_m"]) > 0
    # no certificate in the file: the closest sample of the series is marked
    i = int(np.argmin(series["distance_m"]))
    assert page["closest"]["time_s"] == pytest.approx(series["t"][i], rel=1e-5)
    assert page["closest"]["pair"] == series["pairs"][series["pair"][i]]
    # the report of a planar arm has no 3-D view unless asked
    rep = tmp_path / "r.html"
    assert cli.main(["report", str(src), "--out", str(rep)]) == 0
    assert 'id="view3d"' not in rep.read_text(encoding="utf-8")


# ------------------------------------------------------------------ in Chromium
def _need_browser():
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


def _open(browser, path: Path):
    page = browser.new_page(viewport={"width": 1000, "height": 900})
    log = {"errors": [], "requests": []}
    page.on("console", lambda m: log["errors"].append(m.text) if m.type == "error" else None)
    page.on("pageerror", lambda e: log["errors"].append(str(e)))
    page.on("request", lambda r: log["requests"].append(r.url))
    page.goto(path.resolve().as_uri())
    page.wait_for_function("window.strongarmView3d && (window.strongarmView3d.ready || "
                           "window.strongarmView3d.error)", timeout=60_000)
    assert page.evaluate("window.strongarmView3d.error") is None
    return page, log


def _pixels(png: bytes) -> np.ndarray:
    from PIL import Image

    with Image.open(io.BytesIO(png)) as im:
        return np.asarray(im.convert("RGB")).astype(int)


def _at(page, t: float) -> np.ndarray:
    """The canvas drawn at time t (paused there)."""
    page.evaluate(f"window.strongarmView3d.seek({t})")
    page.wait_for_function(f"Math.abs(window.strongarmView3d.t - {t}) < 1e-9")
    return _pixels(page.locator("#v3d-canvas").screenshot())


def _drawn(img: np.ndarray) -> float:
    """Fraction of pixels away from the background (#f7f8fa) and the floor."""
    bg = np.array([247, 248, 250])
    return float(np.mean(np.abs(img - bg).sum(axis=-1) > 30))


def _check_pictures(page, duration: float, moving: float) -> None:
    a, b = _at(page, 0.0), _at(page, duration / 2)
    assert a.shape == b.shape and a.shape[0] > 300 and a.shape[1] > 600
    for img in (a, b):
        assert _drawn(img) > 0.05  # not blank: the arm, floor and scene are drawn
        assert len(np.unique(img.reshape(-1, 3), axis=0)) > 50  # shaded, not flat
    changed = np.mean(np.abs(a - b).sum(axis=-1) > 40)
    assert changed > moving, changed  # the arm moved between the two times
    assert np.array_equal(a, _at(page, 0.0))  # the same time draws the same picture


@pytest.mark.slow  # the UR5 solve of the session (about 15 to 40 s)
def test_ur5_view_in_chromium(browser, ur5_view):
    page, log = _open(browser, ur5_view)
    try:
        api = page.evaluate("window.strongarmView3d")
        assert api["ready"] and api["playing"]  # it plays by itself
        f0 = api["frames"]
        page.wait_for_timeout(300)
        assert page.evaluate("window.strongarmView3d.frames") > f0
        T = api["duration"]
        _check_pictures(page, T, 0.01)
        # the time slider moves the arm too
        page.evaluate("(() => { const s = document.getElementById('v3d-time'); "
                      "s.value = '250'; s.dispatchEvent(new Event('input')); })()")
        assert page.evaluate("window.strongarmView3d.t") == pytest.approx(0.25 * T, rel=1e-6)
        assert page.evaluate("window.strongarmView3d.playing") is False
        # the certificate's closest pair is marked at its time only
        data = _page_data(ur5_view)
        tc = data["closest"]["time_s"]
        far = 0.0 if tc > T / 2 else T
        page.evaluate(f"window.strongarmView3d.seek({far})")
        assert page.evaluate("window.strongarmView3d.marked") is False
        page.click("#v3d-closest")
        assert page.evaluate("window.strongarmView3d.t") == pytest.approx(tc, rel=1e-6)
        assert page.evaluate("window.strongarmView3d.marked") is True
        readout = page.locator("#v3d-readout").inner_text()
        assert "clearance" in readout and "mm" in readout
        page.click("#v3d-play")
        page.wait_for_timeout(200)
        assert page.evaluate("window.strongarmView3d.playing") is True
        assert log["errors"] == []
        assert log["requests"] == [ur5_view.resolve().as_uri()]  # offline
    finally:
        page.close()


def test_planar_view_in_chromium(browser, tmp_path):
    out = tmp_path / "t1.html"
    assert cli.main(["view", str(T1), "--out", str(out)]) == 0
    assert out.stat().st_size < 1_500_000
    page, log = _open(browser, out)
    try:
        _check_pictures(page, page.evaluate("window.strongarmView3d.duration"), 0.003)
        assert page.locator("#v3d-plot").count() == 0  # no scene: no clearance plot
        assert log["errors"] == [] and log["requests"] == [out.resolve().as_uri()]
    finally:
        page.close()


@pytest.mark.slow  # the UR5 solve of the session (about 15 to 40 s)
def test_report_embeds_the_3d_view_on_the_plots_clock(browser, ur5_result, tmp_path):
    out = tmp_path / "report.html"
    assert cli.main(["report", str(ur5_result), "--out", str(out)]) == 0
    text = out.read_text(encoding="utf-8")
    assert 'id="view3d"' in text and out.stat().st_size <= MAX_BYTES
    assert not NETWORK.search(text)
    page, log = _open(browser, out)
    try:
        assert page.evaluate("window.strongarmReport") == {"plots": 4, "animation": True}
        T = page.evaluate("window.strongarmView3d.duration")
        # a click on a plot moves the 3-D view (and the 2-D animation) there
        canvas = page.locator("#plot-q canvas")
        box = canvas.bounding_box()
        canvas.click(position={"x": box["width"] * 0.6, "y": box["height"] / 2})
        t_click = page.evaluate("window.strongarmAnimation.t")
        assert 0.3 * T < t_click < 0.9 * T
        assert page.evaluate("window.strongarmView3d.t") == pytest.approx(t_click)
        assert page.evaluate("window.strongarmView3d.playing") is False
        # the 3-D view's slider moves the plots' cursor (and the animation)
        page.mouse.move(0, 0)
        page.evaluate("(() => { const s = document.getElementById('v3d-time'); "
                      "s.value = '200'; s.dispatchEvent(new Event('input')); })()")
        assert page.evaluate("window.strongarmAnimation.t") == pytest.approx(0.2 * T)
        readout = page.locator("#plot-tau .readout").inner_text()
        assert readout.startswith(f"t = {0.2 * T:.4g} s"), readout
        assert _drawn(_pixels(page.locator("#v3d-canvas").screenshot())) > 0.05
        assert log["errors"] == [] and log["requests"] == [out.resolve().as_uri()]
    finally:
        page.close()
    # --no-3d leaves it out
    assert cli.main(["report", str(ur5_result), "--out", str(out), "--no-3d"]) == 0
    assert 'id="view3d"' not in out.read_text(encoding="utf-8")


# ------------------------------------------------------------------ one document (issue 34)
_TIMING = re.compile(r"\d+(\.\d+)? s\b")


def _without_times(v):
    """A result document with its wall times and timings in words left out."""
    if isinstance(v, dict):
        return {k: _without_times(x) for k, x in v.items()
                if not (k.endswith("wall_time_s") or k in ("phases_s", "time_s", "plan_s"))}
    if isinstance(v, list):
        return [_without_times(x) for x in v]
    if isinstance(v, str):
        return _TIMING.sub("<t> s", v)
    return v


@pytest.fixture(scope="session")
def ur5_library_result(tmp_path_factory) -> Path:
    """The same UR5 request as ``ur5_result``, from Python: the spec's problem, saved."""
    out = tmp_path_factory.mktemp("ur5lib") / "ur5.json"
    spec = sa.load_spec(EXAMPLES / "ur5_payload.toml")
    sa.solve(spec.problem(), starts=2, jobs=1, improve=False).save(str(out))
    return out


@pytest.mark.slow  # the UR5 solve of the session, and its twin from Python
def test_library_save_writes_the_command_lines_document(ur5_result, ur5_library_result):
    cli_doc = json.loads(ur5_result.read_text())
    lib_doc = json.loads(ur5_library_result.read_text())
    for key in ("scene", "clearance_m", "robustness", "spec", "anytime", "verification"):
        assert key in lib_doc, key
    a, b = _without_times(cli_doc), _without_times(lib_doc)
    assert sorted(a) == sorted(b)
    for key in a:
        assert a[key] == b[key], key


@pytest.mark.slow
def test_view_of_a_library_saved_result_shows_its_obstacles(browser, ur5_library_result,
                                                             tmp_path):
    out = tmp_path / "view.html"
    assert cli.main(["view", str(ur5_library_result), "--out", str(out)]) == 0
    parts = {(p["name"], p["role"]) for p in _page_data(out)["parts"]}
    assert ("pedestal", "obstacle") in parts
    page, log = _open(browser, out)
    try:
        _check_pictures(page, page.evaluate("window.strongarmView3d.duration"), 0.01)
        assert log["errors"] == []
    finally:
        page.close()
