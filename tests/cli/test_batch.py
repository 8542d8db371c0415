"""``strongarm batch``: a folder of requests planned, each answer written whole, bad
request files recorded with their message, the exit rule, bad options refused before
any work."""

from __future__ import annotations

import os
import sqlite3

import pytest
from batch_requests import OUTCOMES, read, without_wall_times, write_requests

from strongarm.analysis import batch
from strongarm.analysis.batch import BatchSummary
from strongarm.analysis.batchindex import BatchRow
from strongarm.cli import main
from strongarm.cli.batch import exit_code

ARGS = ["--jobs", "1", "--no-progress", "--starts", "2", "--samples", "21"]
_PLAN = batch.plan_file


def _dying(path, text, options):
    """``plan_file``, but the worker dies (as if killed) on the JSON request."""
    if path.endswith("pick.json"):
        os._exit(1)
    return _PLAN(path, text, options)


@pytest.fixture(scope="module")
def ran(tmp_path_factory):
    """One batch of every kind of request file, from the command line."""
    d = write_requests(tmp_path_factory.mktemp("requests"))
    out = str(tmp_path_factory.mktemp("answers") / "out")
    import io
    from contextlib import redirect_stdout

    text = io.StringIO()
    with redirect_stdout(text):
        code = main(["batch", d, "--out", out, *ARGS])
    return d, out, code, text.getvalue()


def _rows(out: str) -> dict:
    from contextlib import closing

    with closing(sqlite3.connect(os.path.join(out, "batch.sqlite"))) as c:
        c.row_factory = sqlite3.Row
        return {r["name"]: dict(r) for r in c.execute("SELECT * FROM requests")}


def test_every_request_has_its_row_and_answer(ran):
    d, out, code, text = ran
    rows = _rows(out)
    assert {k: r["outcome"] for k, r in rows.items()} == OUTCOMES
    assert code == 2  # bad request files: exit 2, the others planned all the same
    for name, row in rows.items():
        answer = os.path.join(out, name + ".json")
        assert os.path.isfile(answer) == (row["outcome"] != "bad-input"), name
        assert row["wall_time_s"] >= 0
    assert rows["easy"]["duration"] == pytest.approx(read(os.path.join(out, "easy.json"))
                                                     ["duration"])
    assert rows["impossible"]["duration"] is None
    assert read(os.path.join(out, "impossible.json"))["success"] is False
    assert sorted(os.listdir(out)) == sorted(
        ["batch.sqlite"] + [f"{n}.json" for n, o in OUTCOMES.items() if o != "bad-input"])
    for word in ("certified", "no verified trajectory", "bad input", "5 planned now"):
        assert word in text, word


def test_a_bad_request_file_says_what_is_wrong(ran):
    rows = _rows(ran[1])
    assert "bad.toml" in rows["bad"]["message"]
    assert "torque limit percentage must have 2 values" in rows["bad"]["message"]
    assert "broken.json" in rows["broken"]["message"]
    assert "not valid JSON" in rows["broken"]["message"]


def test_the_answer_is_what_solve_writes(ran, tmp_path):
    d, out, _, _ = ran
    mine = str(tmp_path / "easy.json")
    assert main(["solve", os.path.join(d, "easy.toml"), "--out", mine, "--no-progress",
                 "--jobs", "1", "--samples", "21"]) == 0
    assert without_wall_times(read(os.path.join(out, "easy.json"))) == \
        without_wall_times(read(mine))


def test_a_second_run_plans_nothing(ran, capsys):
    d, out, _, _ = ran
    before = _rows(out)
    assert main(["batch", d, "--out", out, *ARGS]) == 2
    assert "0 planned now, 5 already done" in capsys.readouterr().out
    assert _rows(out) == before


def test_a_killed_worker_stops_the_batch_keeping_its_answers(tmp_path, capsys, monkeypatch):
    d = write_requests(tmp_path / "in", ("easy", "impossible", "pick"))
    out = str(tmp_path / "out")
    monkeypatch.setattr(batch, "plan_file", _dying)
    assert main(["batch", d, "--out", out, *ARGS, "--jobs", "2"]) == 3
    assert "worker processes stopped abruptly" in capsys.readouterr().err
    assert not [f for f in os.listdir(out) if f.startswith(".tmp-")]
    kept = set(_rows(out))
    assert "pick" not in kept
    monkeypatch.setattr(batch, "plan_file", _PLAN)
    assert main(["batch", d, "--out", out, *ARGS]) == 1  # the impossible one: exit 1
    assert f"{3 - len(kept)} planned now, {len(kept)} already done" in " ".join(
        capsys.readouterr().out.split())


def _summary(*outcomes):
    return BatchSummary(rows=[BatchRow(request=f"r{k}.toml", name=f"r{k}", file="f",
                                       sha256="", options="", outcome=o)
                              for k, o in enumerate(outcomes)])


def test_the_exit_rule():
    assert exit_code(_summary("certified", "certified")) == 0
    assert exit_code(_summary("certified", "not-found")) == 1
    assert exit_code(_summary("not-found", "bad-input", "certified")) == 2
    assert exit_code(_summary("bad-input", "error")) == 3


def test_all_certified_exits_0(tmp_path, capsys):
    d = write_requests(tmp_path / "in", ("easy",))
    assert main(["batch", d, "--out", str(tmp_path / "out"), *ARGS]) == 0
    assert main(["batch", "--help"]) == 0
    assert "exit code: 0 if every request is certified" in " ".join(
        capsys.readouterr().out.split())


@pytest.mark.parametrize("case, message", [
    ("file", "is a file, not a directory"),
    ("same", "is DIR"),
    ("empty", "holds no request file"),
    ("time", "--time-limit must be a number of seconds > 0"),
    ("samples", "--samples must be an integer >= 2"),
])
def test_bad_options_exit_2_before_any_work(tmp_path, capsys, case, message):
    d = write_requests(tmp_path / "in", ("easy",))
    out = str(tmp_path / "out")
    extra = []
    if case == "file":
        open(tmp_path / "plain", "w").close()
        out = str(tmp_path / "plain" / "out")
    elif case == "same":
        out = d
    elif case == "empty":
        d = str(tmp_path / "nothing")
        os.mkdir(d)
    else:
        extra = {"time": ["--time-limit", "-1"], "samples": ["--samples", "1"]}[case]
    assert main(["batch", d, "--out", out, *ARGS, *extra]) == 2
    assert message in capsys.readouterr().err
    assert not os.path.exists(tmp_path / "out")  # nothing made, nothing written
    assert sorted(os.listdir(d)) == ([] if case == "empty" else ["easy.toml"])


def test_a_spec_is_the_request_solve_makes_of_it(tmp_path):
    """A URDF arm without a [scene]: checked against itself, as strongarm solve SPEC does."""
    from strongarm.analysis.batch import _spec_request
    from strongarm.cli import build_parser
    from strongarm.cli._args import build_scene, make_request, reserve_of, spec_inputs

    spec = tmp_path / "ur5.toml"
    spec.write_text('[robot]\nurdf = "example:ur5"\n[task]\n'
                    'start_position = [0, -1.2, 1.2, 0, 0, 0]\n'
                    'end_position = [1, -1.2, 1.2, 0, 0, 0]\n[solve]\nsplines = 5\n')
    mine, settings = _spec_request(str(spec))
    args = build_parser().parse_args(["solve", str(spec)])
    args.payload_range = None
    loaded = spec_inputs(args)
    args.payload_range = loaded.payload_range
    scene = build_scene(args, loaded.robot, loaded.scene)
    theirs = make_request(args, loaded.robot, loaded.task, loaded.limits, scene,
                          loaded.inputs(), reserve=reserve_of(args.reserve, loaded))
    assert mine.scene is not None and mine.scene.self_collision
    assert mine.key == theirs.key and settings == {"splines": "5"}
