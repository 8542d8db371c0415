"""Fuzz tests (hypothesis): hostile command lines, spec files and result documents.

* Command lines: every generated argv holds at least one invalid value, so it must be
  rejected during input validation: exit 2, a message and no traceback, no file left
  behind. The expensive entry points (the planner, the baselines, the payload search,
  the analyses, the animation) are replaced by stubs that raise :class:`ReachedWork`,
  so a request that slips through validation fails the test at once instead of
  starting a long optimisation.
* Spec files: ``load_spec`` returns or raises ValueError/KeyError with a message.
* Result documents: ``check_document`` returns or raises ValueError, and ``animate`` /
  ``report`` exit 2 on what it rejects (0 or 2 otherwise), without traceback.
"""

import contextlib
import copy
import functools
import io
import json
import math
import os
import re
import tempfile
import warnings
from unittest import mock

os.environ["MPLBACKEND"] = "Agg"

import pytest  # noqa: E402
from hypothesis import HealthCheck, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402
from hypothesis.strategies import composite  # noqa: E402

from strongarm.cli import main  # noqa: E402

FUZZ = settings(max_examples=40, deadline=None, database=None,
                suppress_health_check=[HealthCheck.function_scoped_fixture,
                                       HealthCheck.too_slow])


# ------------------------------------------------------------------ fixtures (files)
@functools.lru_cache(maxsize=1)
def valid_document() -> dict:
    """A verified trajectory result (JSON form), solved once per session (~1 s)."""
    import strongarm as sa

    robot = sa.PlanarRR()
    limits = sa.Limits.percent_of_static(robot, [50, 75])
    # the brief's T1 with 2 random starts finds nothing; these do (tried in this order)
    for task, seed in (("T2", 1), ("T2", 2), ("T4", 0), ("T4", 1), ("T1", 0)):
        res = sa.solve(robot, sa.paper_task(task), limits, n_splines=4,
                       starts=2 if task != "T1" else 16, seed=seed, jobs=1, init="random")
        if res.success:
            break
    assert res.success, "could not make a valid result document"
    with tempfile.TemporaryDirectory() as d:
        path = os.path.join(d, "valid.json")
        res.save(path)
        with open(path) as f:
            return json.load(f)


VALID_SPEC = """[robot]
builtin = "planar_rr"
[limits]
percent_of_static = [50, 75]
[task]
start_position = [-2.09, 0.0]
end_position = [1.01, 0.26]
[solve]
starts = 1
"""
PAYLOAD_SPEC = VALID_SPEC.replace("percent_of_static = [50, 75]", "torque = [0.409, 0.121]")


def populate(root: str) -> None:
    """The files and directories the generated command lines refer to."""
    doc = valid_document()

    def dump(name, data, raw=False):
        with open(os.path.join(root, name), "w") as f:
            f.write(data if raw else json.dumps(data))

    dump("valid.json", doc)
    dump("nosamples.json", {**doc, "t": [], "q": [], "qd": [], "qdd": [], "tau": []})
    dump("nanq.json", {**doc, "q": [[math.nan, 0.0]] * len(doc["t"])})
    dump("notjson.json", "{not json", raw=True)
    dump("array.json", [1, 2, 3])
    dump("empty.json", "", raw=True)
    dump("afile.txt", "text", raw=True)
    dump("spec.toml", VALID_SPEC, raw=True)
    dump("pspec.toml", PAYLOAD_SPEC, raw=True)
    dump("bad.toml", "[robot\nbuiltin = ", raw=True)
    dump("badspec.toml", VALID_SPEC.replace("[50, 75]", "[50]"), raw=True)
    for d in ("adir", "dir.json", "dir.png", "dir.gif", "dir.html", "dir.csv", "baddb",
              "emptydb"):
        os.mkdir(os.path.join(root, d))
    dump("baddb/analysis.sqlite", "this is not an SQLite database" * 10, raw=True)
    dump("emptydb/analysis.sqlite", "", raw=True)


def tree(root: str) -> set[str]:
    """Every file and directory below ``root`` (relative paths)."""
    out = set()
    for d, dirs, files in os.walk(root):
        for name in dirs + files:
            out.add(os.path.relpath(os.path.join(d, name), root))
    return out


# ------------------------------------------------------------------ running the CLI
class ReachedWork(BaseException):  # noqa: N818 - not an error of the code under test
    """Raised by the stubs of the expensive entry points (not caught by ``main``)."""


WORK = ("strongarm.planner.solve", "strongarm.baselines.time_optimal",
        "strongarm.baselines.effort_bound", "strongarm.payload.max_payload",
        "strongarm.payload.payload_curve", "strongarm.analysis.first.run_first",
        "strongarm.animation.animate")


@contextlib.contextmanager
def work_stubbed(targets=WORK):
    with contextlib.ExitStack() as stack:
        for target in targets:
            def stub(*args, _target=target, **kwargs):
                raise ReachedWork(_target)
            stack.enter_context(mock.patch(target, stub))
        yield


def run_cli(argv: list[str], cwd: str, stub: bool = True) -> tuple[int, str, str]:
    """``main(argv)`` in ``cwd``; returns (exit code, stdout, stderr). An internal error
    (exit 3) is returned with the saved traceback's last lines appended to stderr."""
    out, err = io.StringIO(), io.StringIO()
    with tempfile.TemporaryDirectory() as tb:
        with contextlib.ExitStack() as stack:
            stack.enter_context(mock.patch.object(tempfile, "tempdir", tb))
            stack.enter_context(contextlib.chdir(cwd))
            stack.enter_context(contextlib.redirect_stdout(out))
            stack.enter_context(contextlib.redirect_stderr(err))
            stack.enter_context(warnings.catch_warnings())
            warnings.simplefilter("ignore")
            if stub:
                stack.enter_context(work_stubbed())
            try:
                code = main(argv)
            except ReachedWork as reached:
                pytest.fail(f"invalid input passed validation and reached {reached}: "
                            f"{argv!r}\nstderr: {err.getvalue()}")
        saved = ""
        if code == 3:
            for name in os.listdir(tb):
                with open(os.path.join(tb, name)) as f:
                    lines = f.read().strip().splitlines()
                where = [ln.strip() for ln in lines if ln.strip().startswith("File ")]
                saved += "\n" + "\n".join(where[-3:] + lines[-1:])
    return code, out.getvalue(), err.getvalue() + saved


def check_rejected(argv: list[str], stub: bool = True) -> None:
    """``argv`` holds an invalid value: exit 2, a message, no traceback, no new file."""
    with tempfile.TemporaryDirectory() as root:
        populate(root)
        before = tree(root)
        code, out, err = run_cli(argv, root, stub)
        left = tree(root) - before
    assert "Traceback" not in out + err, (argv, out, err)
    assert code in (0, 1, 2), f"exit {code} for {argv!r}: {err}"
    assert code == 2, f"exit {code} (expected 2: bad input) for {argv!r}\n{out}{err}"
    assert err.strip(), f"no message on stderr for {argv!r}"
    assert not left, f"files left behind {sorted(left)} after exit {code} for {argv!r}"


# ------------------------------------------------------------------ argv strategies
HOSTILE_NUM = ["nan", "NaN", "inf", "-inf", "x", "", "1e400", "--", "0x10"]
OUT_BAD = ["/nonexistent_zz/x.json", "nodir/x.json", "adir", "dir.json", "result.txt", "",
           "x.json.bak"]
POS_BAD = ["nan,0", "inf,0", "0,x", "", "0", "0,0,0", "1e400,0", ",", "0;0", "a,b"]


def limits_lists(n_ok: int = 2):
    wrong_count = st.lists(st.sampled_from(["50%", "1", "0.2", "x"]), min_size=1,
                           max_size=5).filter(lambda v: len(v) != n_ok)
    bad_value = st.lists(st.sampled_from(["0", "0%", "-1", "nan", "inf", "x", "%", "1e400",
                                          "-0.5%", "nan%", ""]), min_size=2, max_size=2)
    mixed = st.just(["50%", "0.1"])
    return st.one_of(wrong_count, bad_value, mixed)


def nonpositive_floats():
    return st.one_of(st.floats(max_value=0.0, allow_nan=False).map(repr),
                     st.sampled_from(["nan", "inf", "-inf", "x", ""]))


def task_names():
    return st.one_of(st.sampled_from(["T7", "", "T0", "nan", "T", "t5", "T1,T2", "T1 T2"]),
                     st.text(max_size=6)).filter(
        lambda s: s.strip().upper() not in ("T1", "T2", "T3", "T4"))


TASK_BAD = {"--task": task_names(), "--start-position": st.sampled_from(POS_BAD),
            "--end-position": st.sampled_from(POS_BAD),
            "--start-velocity": st.sampled_from(POS_BAD),
            "--end-velocity": st.sampled_from(POS_BAD),
            "--link2-length": nonpositive_floats()}
TASK_OK = {"--start-velocity": ["0,0"], "--end-velocity": ["0.1,0"],
           "--link2-length": ["0.3", "1e20"]}


def cmd_spec(command: str, positional_bad, base, ok: dict, bad: dict, combos=()):
    """Strategy of argv lists: ``command``, a base (positional arguments, options), extra
    options (valid, odd or invalid) and, last, at least one invalid item: a bad option
    value, a bad positional argument or an invalid combination of options."""

    @composite
    def build(draw):
        positional, options = draw(st.sampled_from(base))
        kinds = ["flag"] + (["positional"] if positional_bad else []) + (
            ["combo"] if combos else [])
        kind = draw(st.sampled_from(kinds))
        if kind == "positional":
            positional = [draw(st.sampled_from(positional_bad))]
        extras = []
        for name in draw(st.lists(st.sampled_from(sorted(set(ok) | set(bad))), max_size=4)):
            pool = ok.get(name, [])
            use_bad = name in bad and (not pool or draw(st.booleans()))
            value = draw(bad[name]) if use_bad else draw(st.sampled_from(pool))
            extras += fmt(name, value, draw(st.booleans()))
        last = []
        if kind == "flag":
            name = draw(st.sampled_from(sorted(bad)))
            last = fmt(name, draw(bad[name]), draw(st.booleans()))
        elif kind == "combo":
            last = list(draw(st.sampled_from(combos)))
        return [*command.split(), *positional, *options, *extras, *last]

    return build()


def fmt(name: str, value, equals: bool) -> list[str]:
    if value is None:  # store_true flag
        return [name]
    if isinstance(value, list):
        return [name, *value]
    return [f"{name}={value}"] if equals else [name, value]


# ------------------------------------------------------------------ CLI: solve
SOLVE_BASE = [["--task", "T1", "--limits", "50%", "75%"],
              ["--start-position", "0,0", "--end-position", "1,0.5", "--limits", "0.4",
               "0.12"],
              ["spec.toml"]]
SPEC_BAD = ["nope.toml", "adir", "bad.toml", "notjson.json", "badspec.toml", "empty.json"]
SOLVER_OK = {"--splines": ["2", "3,4", "100000"], "--points": ["10"], "--starts": ["1"],
             "--seed": ["0", "3"], "--jobs": ["1", "100000"],
             "--objective": ["time", "energy", "weighted", "effort"],
             "--time-weight": ["0", "2"], "--energy-weight": ["0.5"],
             "--solver": ["sqp", "ipopt", "casadi-sqp"],
             "--init": ["seeded", "random", "continuation"],
             "--transcription": ["auto", "on", "off"], "--max-duration": ["2", "1e20"],
             "--jit": [None], "--no-progress": [None]}
SOLVER_BAD = {"--splines": st.sampled_from(["1", "0", "-2", "2.5", "nan", "", "x", "2,3,4",
                                            "inf", "1e20", "2,,"]),
              "--points": st.sampled_from(["1", "0", "-5", "x", "1e20", "2.5", ""]),
              "--starts": st.sampled_from(["0", "-1", "x", "1.5", ""]),
              "--seed": st.sampled_from(["-1", "x", "1.5", ""]),
              "--jobs": st.sampled_from(["0", "-1", "x", ""]),
              "--objective": st.sampled_from(["fast", ""]),
              "--time-weight": st.sampled_from(["nan", "inf", "-1", "x"]),
              "--energy-weight": st.sampled_from(["nan", "-inf", "-2", "x"]),
              "--solver": st.sampled_from(["slsqp", ""]),
              "--init": st.sampled_from(["bogus"]),
              "--transcription": st.sampled_from(["maybe"]),
              "--max-duration": st.sampled_from(["0", "-1", "nan", "inf", "0.02", "0.01", "x",
                                                 ""])}


def solve_argv():
    ok = {**TASK_OK, **SOLVER_OK, "--payload": ["0", "1e20"], "--samples": ["2", "100000"],
          "--out": ["r.json", "R.JSON"], "--plot": ["f.png", "f.svg"], "--report": ["r.html"]}
    bad = {**TASK_BAD, **SOLVER_BAD, "--payload": nonpositive_floats().filter(
               lambda s: s not in ("0.0", "-0.0")),
           "--limits": limits_lists(),
           "--samples": st.sampled_from(["1", "0", "-3", "x"]),
           "--out": st.sampled_from(OUT_BAD),
           "--plot": st.sampled_from(["fig.gif", "nodir/f.png", "adir", "dir.png", ""]),
           "--report": st.sampled_from(["r.htm", "nodir/r.html", "dir.html", ""])}
    combos = [("--objective", "weighted", "--time-weight", "0", "--energy-weight", "0"),
              ("--task", "T1", "--start-position", "0,0"),
              ("--task", "T2", "--end-position", "1,1")]
    return cmd_spec("solve", SPEC_BAD, SOLVE_BASE, ok, bad, combos)


