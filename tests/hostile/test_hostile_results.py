"""Hostile saved results (files/results.py, read by ``export``, ``view``, ``track``, ``report``,
``animate``): nan or endless values, fields that disagree, a plan that breaks its own limits
-- refused before use naming the field, while an undamaged file still works."""

from __future__ import annotations

import json
import re
import shutil

import numpy as np
import pytest
from hostile_helpers import DATA, _cli, _one_line, _run

from strongarm.cli import main


def test_saved_result_with_nan_gravity_is_refused_by_export_and_view(tmp_path, capsys):
    t1 = json.loads(DATA.read_text())
    robot = t1["robot"] | {"gravity_m_s2": [0.0, float("nan"), 0.0]}
    src = tmp_path / "in.json"
    src.write_text(json.dumps(t1 | {"robot": robot}))
    before = sorted(p.name for p in tmp_path.iterdir())
    assert main(["export", str(src), "--rate", "500", "--out", str(tmp_path / "o.csv")]) == 2
    assert re.search(r"field 'robot'.*gravity_m_s2\[1\] must be finite", capsys.readouterr().err)
    assert main(["view", str(src), "--out", str(tmp_path / "o.html")]) == 2
    assert "gravity_m_s2[1] must be finite" in capsys.readouterr().err
    assert sorted(p.name for p in tmp_path.iterdir()) == before  # nothing written


def test_saved_result_whose_torques_are_nan_is_refused(tmp_path, capsys):
    t1 = json.loads(DATA.read_text())
    tau = np.asarray(t1["tau"], float)
    tau[3, 0] = float("nan")
    src = tmp_path / "in.json"
    doc = json.dumps(t1 | {"tau": tau.tolist()})
    src.write_text(doc)
    assert main(["export", str(src), "--rate", "500", "--out", str(tmp_path / "o.csv")]) == 2
    err = capsys.readouterr().err
    assert "tau" in err and ("finite" in err or "reproduce" in err)


def test_nan_free_copy_of_the_data_still_exports(tmp_path):
    src = tmp_path / "ok.json"
    shutil.copy(DATA, src)
    assert main(["export", str(src), "--rate", "500", "--out", str(tmp_path / "o.csv")]) == 0


@pytest.mark.parametrize("edit, match", [
    (lambda d: d["task"].update(start_position=[0.0, 0.0, 0.0]),
     r"field 'task': start_position gives 3 joints, the samples 'q' 2"),
    (lambda d: d["limits"].update(torque_lower=[-1.0, -1.0, -1.0]),
     r"field 'limits': torque_lower gives 3 joints"),
    (lambda d: d.update(knots=d["knots"][:1]), r"field 'knots' gives 1 joints"),
    (lambda d: d["robot"].update(joint_names=["a", "b", "c"]),
     r"field 'robot': joint_names gives 3 joints"),
    (lambda d: d.update(payload_range_kg=[1.0]), r"field 'payload_range_kg' must be two masses"),
    (lambda d: d.update(payload_range_kg=[5.0, 1.0]), r"'payload_range_kg' must be two masses"),
    (lambda d: d["verification"].update(max_violation=float("nan")),
     r"field 'verification': max_violation must be finite, got nan"),
    (lambda d: d["task"].update(start_pose={"frame": "tip", "position": [0, 0, 0],
                                            "rpy": [0, 0, 0]}),
     r"field 'task' does not fit field 'robot': a pose of frame 'tip' needs a URDF robot"),
])
@pytest.mark.parametrize("command", ["export", "view", "track"])
def test_a_damaged_result_is_refused_before_use(edit, match, command, tmp_path, capsys):
    doc = json.loads(DATA.read_text())
    edit(doc)
    src = tmp_path / "in.json"
    src.write_text(json.dumps(doc))
    argv = {"export": ["export", src, "--rate", "500", "--out", tmp_path / "o.csv"],
            "view": ["view", src, "--out", tmp_path / "o.html"],
            "track": ["track", src, "--out", tmp_path / "o.json"]}[command]
    code, _, err = _cli(argv, capsys, tmp_path)  # track: before "the plan carries no payload"
    assert code == 2 and re.search(match, _one_line(err)), err


def test_export_refuses_a_saved_plan_that_breaks_its_own_limits(tmp_path, capsys):
    doc = json.loads(DATA.read_text())
    doc["limits"]["torque_upper"] = [0.1 * abs(v) for v in doc["limits"]["torque_upper"]]
    doc["limits"]["torque_lower"] = [-0.1 * abs(v) for v in doc["limits"]["torque_lower"]]
    path = tmp_path / "edited.json"
    path.write_text(json.dumps(doc))
    out = tmp_path / "x.csv"
    code = main(["export", str(path), "--rate", "125", "--out", str(out)])
    err = capsys.readouterr().err
    assert code == 2 and "does not meet its own task and limits" in err, err
    assert "torque limit exceeded" in err and not out.exists()


def test_animation_of_an_endless_result_is_refused(capsys, tmp_path, monkeypatch):
    doc = {"t": [0.0, 5e301], "q": [[0.0, 0.0], [1.0, 1.0]], "duration": 5e301,
           "robot": {"name": "planar_rr"}}
    (tmp_path / "r.json").write_text(json.dumps(doc))
    code, err = _run(["animate", "r.json", "--out", "a.gif"], capsys, tmp_path, monkeypatch)
    assert code == 2 and "give --duration" in err


def _bangbang_doc(**changes) -> dict:
    """A time-optimal result document (the fields strongarm bangbang --out writes)."""
    t = [0.0, 0.25, 0.5]
    doc = {"success": True, "status": 0, "message": "", "method": "bang-bang",
           "duration": 0.5, "t": t, "q": [[0.0, 0.0], [0.5, 0.1], [1.0, 0.2]],
           "qd": [[0.0, 0.0]] * 3, "qdd": [[0.0, 0.0]] * 3, "tau": [[0.4, 0.1]] * 3,
           "switch_times": [[0.2], [0.3]], "arcs": [[[0.0, 0.2, "upper"],
                                                      [0.2, 0.5, "lower"]],
                                                     [[0.0, 0.3, "upper"],
                                                      [0.3, 0.5, "lower"]]],
           "final_state_error": 1e-9, "direct_duration": 0.5, "n_intervals": 100,
           "mesh_history": [[100, 0.5]], "robot": {"name": "planar_rr"}}
    return doc | changes


@pytest.mark.parametrize("changes, match", [
    ({"switch_times": [[float("nan")], [0.3]]}, "'switch_times' must be a finite number"),
    ({"switch_times": [[None], [0.3]]}, "'switch_times' must be a finite number"),
    ({"switch_times": [[0.9], [0.3]]}, "times from 0 to 'duration'"),
    ({"arcs": [[[0.0, float("inf"), "upper"]], []]}, "'arcs' must be a finite number"),
    ({"direct_duration": float("nan")}, "'direct_duration' must be a finite number"),
    ({"mesh_history": [[100, float("nan")]]}, "'mesh_history' must be a finite number"),
])
@pytest.mark.parametrize("role", ["RESULT", "--bangbang"])
def test_report_refuses_time_optimal_results_with_nan(changes, match, role, capsys, tmp_path,
                                                      monkeypatch):
    (tmp_path / "bb.json").write_text(json.dumps(_bangbang_doc(**changes)))
    (tmp_path / "ok.json").write_text(json.dumps(_bangbang_doc()))
    argv = (["report", "bb.json"] if role == "RESULT"
            else ["report", "ok.json", "--bangbang", "bb.json"]) + ["--out", "r.html"]
    code, err = _run(argv, capsys, tmp_path, monkeypatch)
    assert code == 2 and match in err and role in err, err
    assert not (tmp_path / "r.html").exists()


def test_a_clean_time_optimal_result_still_reports(capsys, tmp_path, monkeypatch):
    (tmp_path / "bb.json").write_text(json.dumps(_bangbang_doc()))
    code, err = _run(["report", "bb.json", "--out", "r.html"], capsys, tmp_path, monkeypatch)
    assert code == 0, err  # the check refuses damage, not the format
