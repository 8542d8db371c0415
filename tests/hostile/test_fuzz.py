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
import signal
import tempfile
import warnings
from unittest import mock

os.environ["MPLBACKEND"] = "Agg"

import pytest  # noqa: E402
from hypothesis import HealthCheck, given, note, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402
from hypothesis.strategies import composite  # noqa: E402

from strongarm.cli import main  # noqa: E402

FUZZ = settings(deadline=None, database=None,
                suppress_health_check=[HealthCheck.function_scoped_fixture,
                                       HealthCheck.too_slow])


def fuzz(examples: int) -> settings:
    """The fuzz settings with ``examples`` examples (no deadline, no example database)."""
    return settings(FUZZ, max_examples=examples)


# ------------------------------------------------------------------ fixtures (files)
@functools.lru_cache(maxsize=1)
def valid_document() -> dict:
    """A verified trajectory result (JSON form), solved once per session (~1 s)."""
    import strongarm as sa

    robot = sa.PlanarRR()
    limits = sa.Limits.percent_of_static(robot, [50, 75])
    # the brief's T1 with 2 random starts finds nothing; these do (tried in this order)
    for task, seed in (("T2", 1), ("T2", 2), ("T4", 0), ("T4", 1), ("T1", 0)):
        res = sa.solve(sa.Request(robot, sa.paper_task(task), limits, n_splines=4),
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
class ReachedWork(BaseException):
    """Raised by the stubs of the expensive entry points (not caught by ``main``)."""


WORK = ("strongarm.planning.planner.solve", "strongarm.baselines.cache.time_optimal",
        "strongarm.baselines.cache.effort_bound", "strongarm.questions.payload.max_payload",
        "strongarm.questions.curve.payload_curve", "strongarm.analysis.first.run_first",
        "strongarm.display.animation.animate")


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
            # main() installs a SIGTERM handler; give the test process its own back
            stack.callback(signal.signal, signal.SIGTERM, signal.getsignal(signal.SIGTERM))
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
    """Values no positive finite quantity may take (as command-line text)."""
    return st.one_of(st.floats(max_value=0.0, allow_nan=False).map(repr),
                     st.sampled_from(HOSTILE_NUM))


def task_names():
    return st.one_of(st.sampled_from(["T7", "", "T0", "nan", "T", "t5", "T1,T2", "T1 T2"]),
                     st.text(max_size=6)).filter(
        lambda s: s.strip().upper() not in ("T1", "T2", "T3", "T4"))


def _not_a_task_list(s: str) -> bool:
    """True unless ``s`` is a valid ``--tasks`` list (e.g. ``T1,T2`` or ``T1 T2``)."""
    names = [p.strip().upper() for p in s.replace(",", " ").split()]
    return not names or not all(n in ("T1", "T2", "T3", "T4") for n in names)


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
SOLVE_BASE = [([], ["--task", "T1", "--limits", "50%", "75%"]),
              ([], ["--start-position", "0,0", "--end-position", "1,0.5", "--limits", "0.4",
                    "0.12"]),
              (["spec.toml"], [])]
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


@fuzz(100)
@given(solve_argv())
def test_fuzz_solve_argv(argv):
    check_rejected(argv)


# ------------------------------------------------------------------ CLI: bangbang
def bangbang_argv():
    base = [([], ["--task", "T1", "--limits", "50%", "75%"]),
            ([], ["--task", "T3", "--limits", "0.4", "0.12", "--objective", "effort"]),
            ([], ["--start-position", "0,0", "--end-position", "1,0.5", "--limits", "1", "1"])]
    ok = {**TASK_OK, "--payload": ["0", "1e20"], "--objective": ["time", "effort"],
          "--intervals": ["4", "50", "100000"], "--guesses": ["1", "100000"],
          "--jobs": ["1"], "--seed": ["0", "-1"], "--samples": ["2", "100000"],
          "--out": ["b.json"], "--plot": ["b.png", "b.pdf"]}
    bad = {**TASK_BAD, "--payload": nonpositive_floats().filter(
               lambda s: s not in ("0.0", "-0.0")),
           "--limits": limits_lists(),
           "--objective": st.sampled_from(["energy", "weighted", ""]),
           "--max-duration": st.sampled_from(["nan", "0", "-1", "inf", "0.01", "x", ""]),
           "--intervals": st.sampled_from(["3", "0", "-1", "x", "1e3"]),
           "--guesses": st.sampled_from(["0", "-1", "x"]),
           "--jobs": st.sampled_from(["0", "-1", "x"]),
           "--samples": st.sampled_from(["1", "0", "x"]),
           "--out": st.sampled_from(OUT_BAD),
           "--plot": st.sampled_from(["b.gif", "nodir/b.png", "dir.png", "adir", ""])}
    combos = [("--objective", "time", "--max-duration", "5"),
              ("--task", "T1", "--start-position", "0,0")]
    return cmd_spec("bangbang", [], base, ok, bad, combos)


@fuzz(100)
@given(bangbang_argv())
def test_fuzz_bangbang_argv(argv):
    check_rejected(argv)


# ------------------------------------------------------------------ CLI: payload
def payload_argv():
    base = [([], ["--task", "T1", "--limits", "0.409", "0.121"]),
            ([], ["--start-position", "0,0", "--end-position", "1,0.5", "--limits", "1", "1"]),
            (["pspec.toml"], [])]
    ok = {**TASK_OK, "--payload": ["0"], "--payload-frame": ["tip"],
          "--method": ["nlp", "bisect"], "--durations": ["1,2", "1.5x,2x"],
          "--splines": ["2", "3,4"], "--points": ["10"], "--starts": ["0", "2"],
          "--seed": ["0"], "--jobs": ["1"], "--resolution": ["0.5"],
          "--max-mass": ["1", "1e20"], "--max-duration": ["2", "1e20"],
          "--samples": ["2"], "--out": ["p.json"], "--csv": ["c.csv"], "--plot": ["p.png"],
          "--no-progress": [None]}
    bad = {**TASK_BAD,
           "--payload": st.sampled_from(["1", "nan", "-1", "0.5", "inf", "x"]),
           "--payload-frame": st.sampled_from(["link3", "tool0"]),
           "--limits": st.one_of(limits_lists(), st.just(["50%", "75%"])),
           "--method": st.sampled_from(["newton", ""]),
           "--durations": st.sampled_from(["", "x", "0", "-1", "nan", "inf", "1,,2", "1xx",
                                           "2y", ",".join(["1"] * 51), "-2x"]),
           "--splines": st.sampled_from(["1", "x", "", "2,3,4", "2.5", "nan"]),
           "--points": st.sampled_from(["1", "0", "x"]),
           "--starts": st.sampled_from(["-1", "x"]),
           "--seed": st.sampled_from(["-1", "x"]),
           "--jobs": st.sampled_from(["0", "-1"]),
           "--resolution": st.sampled_from(["0", "1", "nan", "-0.5", "2", "inf", "x"]),
           "--max-mass": st.sampled_from(["0", "-1", "nan", "inf", "x"]),
           "--max-duration": st.sampled_from(["0", "nan", "inf", "0.01", "-1"]),
           "--samples": st.sampled_from(["1", "0"]),
           "--out": st.sampled_from(OUT_BAD),
           "--csv": st.sampled_from(["c.txt", "nodir/c.csv", "dir.csv"]),
           "--plot": st.sampled_from(["p.gif", "nodir/p.png", "dir.png"])}
    # --csv / --plot need --durations, which needs --method nlp: with bisect the pair is
    # invalid whether or not a valid --durations came before it
    combos = [("--method", "bisect", "--durations", "1,2"),
              ("--method", "bisect", "--csv", "c.csv"), ("--method", "bisect", "--plot", "p.png")]
    return cmd_spec("payload", SPEC_BAD, base, ok, bad, combos)


@fuzz(100)
@given(payload_argv())
def test_fuzz_payload_argv(argv):
    check_rejected(argv)


# ------------------------------------------------------------------ CLI: animate, report
RESULT_BAD = ["nope.json", "adir", "notjson.json", "array.json", "empty.json",
              "nosamples.json", "nanq.json", "afile.txt"]


def animate_argv():
    base = [(["valid.json"], ["--out", "x.gif"])]
    ok = {"--fps": ["2", "30", "120"], "--duration": ["1", "1e20"],
          "--projection": ["xy", "xz", "yz"], "--out": ["x.gif", "X.GIF"]}
    bad = {"--out": st.sampled_from(["x.txt", "nodir/x.gif", "adir", "dir.gif", "", "x.json"]),
           "--fps": st.sampled_from(["0", "-1", "nan", "inf", "121", "x", "1e20"]),
           "--duration": st.sampled_from(["0", "-1", "nan", "inf", "x"]),
           "--projection": st.sampled_from(["xx", "", "XY"])}
    return cmd_spec("animate", RESULT_BAD, base, ok, bad)


def report_argv():
    base = [(["valid.json"], ["--out", "r.html"])]
    ok = {"--bangbang": ["valid.json"], "--projection": ["xy", "xz", "yz"],
          "--out": ["r.html"]}
    bad = {"--out": st.sampled_from(["r.htm", "nodir/r.html", "adir", "dir.html", ""]),
           "--bangbang": st.sampled_from(RESULT_BAD),
           "--projection": st.sampled_from(["xx", ""])}
    return cmd_spec("report", RESULT_BAD, base, ok, bad)


@fuzz(100)
@given(animate_argv())
def test_fuzz_animate_argv(argv):
    check_rejected(argv)


@fuzz(100)
@given(report_argv())
def test_fuzz_report_argv(argv):
    check_rejected(argv)


# ------------------------------------------------------------------ CLI: analysis
def analysis_first_argv():
    base = [([], ["--out", "res"]), ([], ["--out", "adir"])]
    ok = {"--tasks": ["T1", "T1,T2"], "--splines": ["2", "2-4", "2,4", "2-100000"],
          "--starts": ["1"], "--seed": ["0"], "--points": ["10"],
          "--solver": ["sqp", "ipopt"], "--init": ["random", "seeded"], "--jobs": ["1"],
          "--scheduler": ["tcp://127.0.0.1:1"], "--no-progress": [None],
          "--limits": [["50%", "75%"], ["60", "80"]], "--reference": ["computed"]}
    bad = {"--out": st.sampled_from(["afile.txt", "nodir/sub", ""]),
           "--tasks": st.one_of(st.sampled_from(["", ",", "T9", "T1,T1", "T1,x", "t1,T5"]),
                                task_names().filter(_not_a_task_list)),
           "--splines": st.sampled_from(["1", "x", "5-2", "", "2,2", "2-x", "1e20", "-3",
                                         "2--4", "-", "0-3", "2-100000000000"]),
           "--starts": st.sampled_from(["0", "-1", "x"]),
           "--seed": st.sampled_from(["-1", "x"]),
           "--points": st.sampled_from(["1", "0", "x"]),
           "--limits": st.one_of(limits_lists(), st.just(["1e6", "1"])),
           "--jobs": st.sampled_from(["0", "-1", "x"]),
           "--scheduler": st.sampled_from(["", "  "]),
           "--reference": st.sampled_from(["book", ""]),
           "--solver": st.sampled_from(["slsqp"]), "--init": st.sampled_from(["x"])}
    combos = [("--reference", "paper", "--limits", "40%", "75%")]
    return cmd_spec("analysis first", [], base, ok, bad, combos)


@fuzz(100)
@given(analysis_first_argv())
def test_fuzz_analysis_first_argv(argv):
    check_rejected(argv)


@fuzz(100)
@given(st.one_of(
    st.tuples(st.sampled_from(["nope", "afile.txt", "adir", "baddb", "emptydb",
                               "valid.json", ""])),
    st.tuples(st.sampled_from(["adir", "baddb"]), st.sampled_from(["--bogus", "extra"])),
    st.just(())))
def test_fuzz_analysis_plot_argv(args):
    check_rejected(["analysis", "plot", *args], stub=False)


# ------------------------------------------------------------------ spec documents
def toml_string(s: str) -> str:
    out = []
    for ch in s:
        if ch in '"\\':
            out.append("\\" + ch)
        elif ord(ch) < 0x20 or ord(ch) == 0x7F:
            out.append(f"\\u{ord(ch):04x}")
        else:
            out.append(ch)
    return '"' + "".join(out) + '"'


def toml_key(k: str) -> str:
    return k if re.fullmatch(r"[A-Za-z0-9_-]+", k) else toml_string(k)


def toml_value(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if math.isnan(v):
            return "nan"
        if math.isinf(v):
            return "inf" if v > 0 else "-inf"
        return repr(v)
    if isinstance(v, str):
        return toml_string(v)
    if isinstance(v, list):
        return "[" + ", ".join(toml_value(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{" + ", ".join(f"{toml_key(k)} = {toml_value(x)}" for k, x in v.items()) + "}"
    raise TypeError(type(v))


def to_toml(doc: dict) -> str:
    """A TOML text: top-level non-table values first, then one [section] per table."""
    lines = [f"{toml_key(k)} = {toml_value(v)}" for k, v in doc.items()
             if not isinstance(v, dict)]
    for k, v in doc.items():
        if isinstance(v, dict):
            lines.append(f"[{toml_key(k)}]")
            lines += [f"{toml_key(kk)} = {toml_value(vv)}" for kk, vv in v.items()]
    return "\n".join(lines) + "\n"


SCALARS = st.one_of(
    st.integers(-3, 300), st.integers(min_value=-2**70, max_value=2**70),
    st.floats(), st.sampled_from([math.nan, math.inf, -math.inf, 0.0, -1.0, 1e20, 1e-300]),
    st.booleans(), st.sampled_from(["", "x", "planar_rr", "50%", "1.0", "tip", "time", "nan"]),
    st.text(max_size=4))
VALUES = st.recursive(SCALARS, lambda inner: st.lists(inner, max_size=4) | st.dictionaries(
    st.sampled_from(["a", "mass", "x", "0"]), inner, max_size=3), max_leaves=6)
NUMBERS = st.one_of(st.floats(-5, 5), st.integers(-5, 5), st.floats(),
                    st.sampled_from([math.nan, math.inf, 1e20, 0.0]))


def vectors(lo: float = -3.0, hi: float = 3.0):
    plausible = st.lists(st.floats(lo, hi), min_size=2, max_size=2)
    return st.one_of(plausible, plausible, st.lists(NUMBERS, max_size=4), NUMBERS,
                     st.lists(st.lists(NUMBERS, max_size=2), max_size=2), VALUES)


def section(keys: dict):
    """A table with a random subset of ``keys`` (each with its strategy), sometimes an
    unknown key, or a value of the wrong type instead of a table."""
    table = st.fixed_dictionaries({}, optional=keys)
    unknown = st.dictionaries(st.sampled_from(["bogus", "Torque", ""]), VALUES, max_size=1)
    tables = st.builds(lambda a, b: {**a, **b}, table, unknown)
    return st.one_of(table, table, table, tables, VALUES)


PAYLOAD_TABLE = st.one_of(
    st.fixed_dictionaries({"mass": st.one_of(st.floats(0, 5), NUMBERS, VALUES)},
                          optional={"frame": st.one_of(st.just("tip"), VALUES),
                                    "offset": st.one_of(st.lists(st.floats(-1, 1), min_size=3,
                                                                 max_size=3), VALUES),
                                    "inertia": st.one_of(st.floats(0, 1), VALUES)}),
    VALUES)
ROBOT = section({"builtin": st.one_of(st.just("planar_rr"), st.just("planar_rr"), VALUES),
                 "link2_length": st.one_of(st.floats(0.1, 1), NUMBERS, VALUES),
                 "payload": PAYLOAD_TABLE,
                 "urdf": st.sampled_from(["nope.urdf", "", "example:nope", "example:", 5]),
                 "gravity": vectors(), "joints": VALUES, "fixed": VALUES, "name": VALUES})
LIMITS = section({"torque": vectors(0.05, 2), "percent_of_static": vectors(10, 200),
                  "torque_lower": vectors(-2, -0.05), "torque_upper": vectors(0.05, 2),
                  "stall_torque": vectors(0.1, 3), "no_load_speed": vectors(1, 50),
                  "max_velocity": vectors(1, 50), "max_acceleration": vectors(1, 500),
                  "max_jerk": vectors(1, 1e4), "position_lower": vectors(-10, -5),
                  "position_upper": vectors(5, 10)})
TASK = section({"name": VALUES, "start_position": vectors(), "end_position": vectors(),
                "start_velocity": vectors(), "end_velocity": vectors(),
                "start_acceleration": vectors(), "end_acceleration": vectors()})
SOLVE = section({"splines": st.one_of(st.integers(0, 12), st.lists(st.integers(0, 8),
                                                                    max_size=3), VALUES),
                 "points": st.one_of(st.integers(-1, 500), VALUES),
                 "starts": st.one_of(st.integers(-1, 50), VALUES),
                 "seed": st.one_of(st.integers(-1, 10), VALUES),
                 "objective": st.one_of(st.sampled_from(["time", "energy", "weighted",
                                                         "effort", "fast"]), VALUES),
                 "init": st.one_of(st.sampled_from(["seeded", "random", "x"]), VALUES),
                 "solver": st.one_of(st.sampled_from(["sqp", "ipopt", "slsqp"]), VALUES),
                 "max_duration": st.one_of(st.floats(0.1, 100), NUMBERS, VALUES),
                 "time_weight": NUMBERS, "energy_weight": NUMBERS})
SPEC_DOCS = st.fixed_dictionaries(
    {}, optional={"robot": ROBOT, "limits": LIMITS, "task": TASK, "solve": SOLVE,
                  "extra": VALUES})


SPEC_TAIL = '[limits]\ntorque = [0.4, 0.12]\n[task]\nstart_position = [0.0, 0.0]\n' \
    'end_position = [1.0, 0.5]\n'


def check_spec(text: str) -> None:
    """``load_spec`` on ``text`` returns a Spec or raises ValueError/KeyError with a
    message; any other exception propagates (and fails the test)."""
    from strongarm.files.spec import Spec, load_spec

    with tempfile.TemporaryDirectory() as d:
        path = os.path.join(d, "spec.toml")
        with open(path, "w", encoding="utf-8") as f:
            f.write(text)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            try:
                spec = load_spec(path)
            except (ValueError, KeyError) as err:
                assert str(err).strip(), f"{type(err).__name__} without a message"
                return
    assert isinstance(spec, Spec)


@fuzz(200)
@given(st.one_of(SPEC_DOCS.map(to_toml), SPEC_DOCS.map(to_toml), SPEC_DOCS.map(to_toml),
                 st.text(max_size=40)))
def test_fuzz_load_spec(text):
    note(text)
    check_spec(text)


# ------------------------------------------------------------------ result documents
SAMPLES = ("t", "q", "qd", "qdd", "tau")
WRONG = ["abc", 5, None, {}, True, [["a"]], [[1.0, 2.0], [3.0]], [[[1.0]]], [1, "x"], [None]]
BAD_NUMBERS = [math.nan, math.inf, -math.inf]


@composite
def mutation(draw):
    key = draw(st.sampled_from(SAMPLES))
    return draw(st.one_of(
        st.tuples(st.just("set"), st.just(key), st.sampled_from(WRONG)),
        st.tuples(st.just("shorten"), st.just(key), st.integers(0, 200)),
        st.tuples(st.just("narrow"), st.sampled_from(SAMPLES[1:])),
        st.tuples(st.just("nonfinite"), st.just(key), st.integers(0, 200),
                  st.sampled_from(BAD_NUMBERS)),
        st.tuples(st.just("t"), st.sampled_from(["constant", "zeros", "offset", "reversed",
                                                 "scaled"])),
        st.tuples(st.just("delete"), st.sampled_from(
            [*SAMPLES, "duration", "limits", "robot", "task", "success", "format"])),
        st.tuples(st.just("set"), st.just("limits"), st.sampled_from(
            ["none", 5, [], True, {"torque_lower": "x"}, {"torque_lower": [1.0]}])),
        st.tuples(st.just("set"), st.just("success"), st.sampled_from(["yes", 1, None])),
        st.tuples(st.just("set"), st.just("duration"), st.sampled_from(
            ["x", -1, 0, math.nan, math.inf, 1e20, None, [1], True])),
        st.tuples(st.just("set"), st.just("robot"), st.sampled_from(
            ["x", 5, {}, {"links": []}, {"links": "x"}, {"name": 5},
             {"links": [{"length": "x"}] * 2}, {"links": [{"length": 0.1}] * 3}])),
        st.tuples(st.just("set"), st.just("task"), st.sampled_from(
            ["x", {}, {"start_position": "x"}]))))


def mutate(doc: dict, mutations) -> dict:
    doc = copy.deepcopy(doc)
    for m in mutations:
        op, *rest = m
        if op == "set":
            doc[rest[0]] = copy.deepcopy(rest[1])
        elif op == "delete":
            doc.pop(rest[0], None)
        elif op == "shorten" and isinstance(doc.get(rest[0]), list):
            doc[rest[0]] = doc[rest[0]][:rest[1] % max(1, len(doc[rest[0]]))]
        elif op == "narrow" and isinstance(doc.get(rest[0]), list):
            doc[rest[0]] = [r[:1] if isinstance(r, list) else r for r in doc[rest[0]]]
        elif op == "nonfinite" and isinstance(doc.get(rest[0]), list) and doc[rest[0]]:
            arr = doc[rest[0]]
            i = rest[1] % len(arr)
            if isinstance(arr[i], list) and arr[i]:
                arr[i][0] = rest[2]
            else:
                arr[i] = rest[2]
        elif op == "t" and isinstance(doc.get("t"), list) and doc["t"]:
            t = doc["t"]
            doc["t"] = {"constant": [t[-1]] * len(t), "zeros": [0.0] * len(t),
                        "offset": [v + 0.5 for v in t] if all(
                            isinstance(v, int | float) for v in t) else t,
                        "reversed": t[::-1],
                        "scaled": [2 * v for v in t] if all(
                            isinstance(v, int | float) for v in t) else t}[rest[0]]
    return doc


def check_result_document(mutations, not_object: bool = False) -> None:
    """``check_document`` on the mutated valid document returns or raises ValueError;
    ``animate`` and ``report`` exit 2 on a document it rejects (0 or 2 otherwise, 0 on
    the valid one), without traceback, leaving only their output on success."""
    from strongarm.files.results import check_document

    doc = mutate(valid_document(), mutations)
    if not_object:
        doc = [doc]
    try:
        check_document(doc)
        accepted = True
    except ValueError as err:  # InputError; anything else fails the test
        assert str(err).strip()
        accepted = False
    with tempfile.TemporaryDirectory() as root:
        with open(os.path.join(root, "r.json"), "w") as f:
            json.dump(doc, f)  # NaN and Infinity as JavaScript's literals
        before = tree(root)
        for argv, out in ((["animate", "r.json", "--out", "x.gif", "--fps", "2",
                            "--duration", "1"], "x.gif"),
                          (["report", "r.json", "--out", "x.html"], "x.html")):
            code, stdout, stderr = run_cli(argv, root, stub=False)
            assert "Traceback" not in stdout + stderr, (argv, stderr)
            assert code in (0, 2), f"{argv[0]}: exit {code}: {stderr}"
            if not accepted:
                assert code == 2, f"{argv[0]}: exit {code} on a document check_document " \
                                  f"rejects: {stdout}{stderr}"
            if not mutations and not not_object:
                assert code == 0, f"{argv[0]} failed on the valid document: {stderr}"
            made = tree(root) - before
            if code == 0:
                assert made == {out}, made
                os.unlink(os.path.join(root, out))
            else:
                assert not made, f"{argv[0]}: files left behind {sorted(made)}"


@fuzz(50)
@given(st.lists(mutation(), max_size=3), st.booleans())
def test_fuzz_result_document(mutations, not_object):
    note(f"mutations: {mutations!r}")
    check_result_document(mutations, not_object)


# ------------------------------------------------------------------ defects found
# The minimal inputs of the defects these fuzz tests found, replayed every run (the
# random search above need not meet them again). Each fails until src/ is fixed.
SPEC_TAIL = ('[limits]\ntorque = [0.4, 0.12]\n[task]\nstart_position = [0.0, 0.0]\n'
             'end_position = [1.0, 0.5]\n')
BUILTIN = '[robot]\nbuiltin = "planar_rr"\n'


@pytest.mark.parametrize("argv", [
    # options beside a spec file are ignored without being checked
    ["solve", "spec.toml", "--payload=-1"],
    ["solve", "spec.toml", "--end-position", "nan,0"],
    ["solve", "spec.toml", "--link2-length=-1"],
    ["payload", "pspec.toml", "--link2-length=-1"],
    ["payload", "pspec.toml", "--end-velocity", ""],
    # a negative seed is not checked before the planner starts
    ["solve", "--task", "T1", "--limits", "50%", "75%", "--seed", "-1"],
    ["payload", "--task", "T1", "--limits", "0.409", "0.121", "--seed", "-1"],
    # a huge spline range is expanded before its size is checked: MemoryError, exit 3
    ["analysis", "first", "--out", "res", "--splines", "2-100000000000"],
])
def test_found_argv(argv):
    check_rejected(argv)


@pytest.mark.parametrize("text", [
    '[robot]\npayload = 2\n[task]\n',
    BUILTIN + 'payload = {mass = []}\n' + SPEC_TAIL,
    BUILTIN + 'payload = {mass = 1.0, offset = 5}\n' + SPEC_TAIL,
    BUILTIN + 'payload = {mass = 1.0, inertia = [1, 2]}\n' + SPEC_TAIL,
    BUILTIN + 'link2_length = []\n' + SPEC_TAIL,
    BUILTIN + SPEC_TAIL + '[solve]\nmax_duration = ' + "9" * 30 + "\n",
])
def test_found_spec(text):
    check_spec(text)


@pytest.mark.parametrize("mutations", [
    [("set", "robot", "x")],
    [("set", "robot", {"links": "x"})],
    [("set", "task", "x")],
])
def test_found_result_document(mutations):
    check_result_document(mutations)
