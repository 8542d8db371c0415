"""Plan a folder of requests, resumably, on local worker processes or a Dask cluster.

A request is a file of the folder (not its sub-folders; names starting with ``.`` are
skipped): a TOML spec (``*.toml``, as ``strongarm solve SPEC`` reads it, its ``[solve]``
section included) or the JSON form of a :class:`~strongarm.model.request.Request`
(``*.json``, format ``strongarm.request/1``). Each is planned as ``strongarm solve``
plans it, in one worker (``jobs=1`` inside), and its answer -- the result document
``strongarm.trajectory/1``, certified or saying why not -- written atomically as
``OUT/<name>.json``; then its row goes into the index ``OUT/batch.sqlite``
(:mod:`.batchindex`). A request file that is refused is a row saying why (the message
names the quantity) and no answer file; it does not stop the batch.

The workers are the analyses' (:class:`strongarm.analysis.runner.Pool`): this process,
local processes, or the workers of a Dask scheduler. Spec files are read where they are
planned, so Dask workers must see the folder at the same path (a shared file system);
a JSON request travels with its task. Only this process writes files. Interrupted
(Ctrl-C, SIGTERM), it cancels what has not finished and stops its local workers; every
answer written stays, and the next run with the same options skips every request whose
file has not changed since.
"""

from __future__ import annotations

import hashlib
import os
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field

from .. import defaults
from ..errors import InputError
from .batchindex import INDEX_NAME, BatchIndex, BatchRow, finished, options_text

SUFFIXES = (".toml", ".json")
_LOCK = threading.Lock()  # one request at a time per process (solvers are cached, shared)
# what the command line, too, calls bad input (its exit 2)
BAD_INPUT = (InputError, ValueError, KeyError, FileNotFoundError)


@dataclass(frozen=True)
class BatchOptions:
    """What every request of a batch is planned with (``strongarm solve``'s defaults).

    Attributes
    ----------
    time_limit : float or None
        Seconds each request may take (None: ``strongarm solve``'s default).
    improve : bool or "auto"
        In a scene: the NLP after the first certified plan (:func:`strongarm.solve`).
    seed : int or None
        Seed of every request; None: a spec's ``[solve] seed``, else 0.
    starts : int or None
        Random starts of every request; None: a spec's ``[solve] starts``, else
        :func:`strongarm.solve`'s default.
    samples : int
        Samples of the trajectory written to each answer (>= 2).
    """

    time_limit: float | None = None
    improve: bool | str = defaults.IMPROVE
    seed: int | None = None
    starts: int | None = None
    samples: int = 201

    def __post_init__(self):
        t = self.time_limit
        if t is not None and (isinstance(t, bool) or not isinstance(t, int | float)
                              or not 0 < t < 1e9):
            raise InputError(f"time_limit must be a number of seconds > 0, got {t!r}")
        if self.improve not in (True, False, "auto"):
            raise InputError(f"improve must be True, False or 'auto', got {self.improve!r}")
        for label, v, least in (("seed", self.seed, 0), ("starts", self.starts, 0),
                                ("samples", self.samples, 2)):
            if v is not None and (isinstance(v, bool) or not isinstance(v, int) or v < least):
                raise InputError(f"{label} must be an integer >= {least}, got {v!r}")

    def as_dict(self) -> dict:
        """The options as the index keeps them."""
        return {"time_limit": self.time_limit, "improve": self.improve, "seed": self.seed,
                "starts": self.starts, "samples": self.samples}


@dataclass
class BatchSummary:
    """What a batch answered: one row per request file of the folder, in name order.

    Attributes
    ----------
    rows : list of BatchRow
        Every request's outcome, T (s), wall time (s) and message
        (:class:`strongarm.analysis.batchindex.BatchRow`), this run's or an earlier one's.
    ran : int
        Requests planned by this run.
    skipped : int
        Requests answered by an earlier run (same file, same options).
    out : str
        The output directory.
    wall_time_s : float
        This run, s.
    """

    rows: list[BatchRow] = field(default_factory=list)
    ran: int = 0
    skipped: int = 0
    out: str = ""
    wall_time_s: float = 0.0

    def count(self, outcome: str) -> int:
        """The number of rows with ``outcome``.

        Parameters
        ----------
        outcome : {"certified", "not-found", "bad-input", "error"}

        Returns
        -------
        int
        """
        return sum(r.outcome == outcome for r in self.rows)

    @property
    def success(self) -> bool:
        """Whether every request has a certified plan."""
        return all(r.outcome == "certified" for r in self.rows)


@dataclass
class _Item:
    request: str  # the file's name in the folder
    name: str
    path: str
    sha256: str
    text: str | None  # a JSON request's text (sent to the worker); None: read there
    refused: str | None = None  # why it cannot be planned at all (a name taken twice)


# ---------------------------------------------------------------- finding the requests
def find_requests(directory: str, out: str | None = None) -> list[_Item]:
    """The request files of ``directory`` in name order (see the module notes).

    Raises
    ------
    InputError
        If ``directory`` is not a folder, holds no request file, or is ``out``.
    """
    if not os.path.isdir(directory):
        raise InputError(f"request folder {directory!r} is not a directory")
    if out is not None and os.path.isdir(out) and os.path.samefile(directory, out):
        raise InputError(f"the output directory {out!r} is the request folder: its answers "
                         "(*.json) would be read as requests; give another")
    names = sorted(f for f in os.listdir(directory) if not f.startswith(".")
                   and f.lower().endswith(SUFFIXES)
                   and os.path.isfile(os.path.join(directory, f)))
    if not names:
        raise InputError(f"request folder {directory!r} holds no request file (*.toml "
                         "specs, *.json requests)")
    items: list[_Item] = []
    seen: dict[str, str] = {}
    for f in names:
        path = os.path.join(directory, f)
        item = _read(f, path)
        name = item.name
        if name in seen:
            item.refused = (f"request file {path!r}: its answer {name}.json would replace "
                            f"that of {seen[name]!r}; rename one")
        seen.setdefault(name, path)
        items.append(item)
    return items


def _read(f: str, path: str) -> _Item:
    """Request file ``f``: hashed; a JSON request's text read (a file too large or not
    UTF-8 text is refused here, a spec's by the worker that reads it)."""
    from ..files.validate import read_text

    name = os.path.splitext(f)[0]
    try:
        if f.lower().endswith(".json"):
            text = read_text(path, path, "request file")
            return _Item(f, name, path, hashlib.sha256(text.encode()).hexdigest(), text)
        with open(path, "rb") as fh:
            data = fh.read(defaults.MAX_INPUT_BYTES + 1)
        return _Item(f, name, path, hashlib.sha256(data).hexdigest(), None)
    except InputError as err:
        return _Item(f, name, path, "", None, str(err))
    except OSError as err:
        return _Item(f, name, path, "", None, f"request file {path!r}: cannot be read "
                                              f"({err.strerror})")


# ---------------------------------------------------------------- worker side
def _spec_request(path: str):
    """The request and solve settings of a spec, as ``strongarm solve SPEC`` makes them
    without options (cli/_args.py: a URDF arm with collision geometry and no ``[scene]``
    is checked against itself)."""
    from ..files.spec import load_spec
    from ..model.scene.arm import arm_geometry, has_collision_geometry
    from ..model.scene.scene import Scene

    spec = load_spec(path)
    scene = spec.scene
    if scene is None and hasattr(spec.robot, "urdf_path") and \
            has_collision_geometry(spec.robot):
        scene = Scene()
    if scene is not None:
        arm_geometry(spec.robot, scene)  # lengths and names checked: bad input
    return spec.request(scene=scene), dict(spec.solve)


def plan_file(path: str, text: str | None, options: dict) -> dict:
    """Plan one request file (in a worker): its outcome, T (s), wall time (s), message
    and, unless the input was refused, its result document."""
    t0 = time.perf_counter()
    with _LOCK:
        try:
            doc, res = _plan(path, text, options)
        except BAD_INPUT as err:
            msg = err.args[0] if isinstance(err, KeyError) and err.args else str(err)
            if path not in msg:
                msg = f"request file {path!r}: {msg}"
            return {"outcome": "bad-input", "message": msg, "duration": None,
                    "wall_time_s": time.perf_counter() - t0, "document": None}
        except Exception as err:  # noqa: BLE001 - a bug: this request's row says so
            return {"outcome": "error", "message": f"internal error ({type(err).__name__}): "
                    f"{err}", "duration": None, "wall_time_s": time.perf_counter() - t0,
                    "document": None}
    return {"outcome": "certified" if res.success else "not-found",
            "message": str(res.message), "document": doc,
            "duration": float(res.duration) if res.success else None,
            "wall_time_s": time.perf_counter() - t0}


def _plan(path: str, text: str | None, options: dict):
    from ..model.request import Request
    from ..nlp.solvers import SolverOptions
    from ..planning.planner import solve

    if text is None:
        request, settings = _spec_request(path)
    else:
        request, settings = Request.from_json(text), {}
    given = {k: options[k] for k in ("seed", "starts") if options[k] is not None}
    settings = settings | given  # the options over a spec's [solve]
    t0 = time.perf_counter()
    res = solve(request, starts=settings.get("starts"),
                seed=settings.get("seed", defaults.SEED), jobs=1,
                solver=SolverOptions(method=settings.get("solver", defaults.SOLVER)),
                init=settings.get("init", defaults.INIT), progress=False,
                time_limit=options["time_limit"], improve=options["improve"])
    res.wall_time_s = time.perf_counter() - t0
    return res.to_dict(samples=options["samples"]), res


# ---------------------------------------------------------------- parent side
def solve_batch(directory: str, out: str, *, time_limit: float | None = None,
                improve: bool | str = defaults.IMPROVE, seed: int | None = None,
                starts: int | None = None, samples: int = 201, jobs: int | None = None,
                scheduler=None, progress: bool = False,
                on_row: Callable[[BatchRow], None] | None = None) -> BatchSummary:
    """Plan every request file of a folder; resumable (see :mod:`strongarm.analysis.batch`).

    Parameters
    ----------
    directory : str
        The folder of request files: TOML specs (``*.toml``) and JSON requests
        (``*.json``, :meth:`strongarm.Request.to_json`).
    out : str
        The output directory (made if missing; its parent must exist): ``<name>.json``
        per request (the result document, as ``strongarm solve --out`` writes it) and
        the index ``batch.sqlite``.
    time_limit : float, optional
        Seconds each request may take (default: :func:`strongarm.solve`'s).
    improve : bool or "auto"
        In a scene, the NLP after the first certified plan (:func:`strongarm.solve`).
    seed : int, optional
        Seed of every request (default: a spec's ``[solve] seed``, else 0).
    starts : int, optional
        Random starts of every request (default: a spec's ``[solve] starts``, else
        :func:`strongarm.solve`'s).
    samples : int
        Trajectory samples in each answer (default 201).
    jobs : int, optional
        Local worker processes (default: the cores; 1: this process). Ignored with
        ``scheduler``.
    scheduler : str or distributed.Client, optional
        A Dask scheduler's address (``tcp://host:8786``) or a client: its workers plan
        the requests (start them with one thread each).
    progress : bool
        A progress bar on stderr.
    on_row : callable, optional
        Called with each row this run writes, as it is written.

    Returns
    -------
    BatchSummary
        Every request's row, this run's or an earlier one's.

    Raises
    ------
    InputError
        Before any work, if the folder holds no request, an option is out of range, or
        ``out`` cannot be made.
    """
    from ..files.outputs import check_output, make_directory

    t0 = time.perf_counter()
    opts = BatchOptions(time_limit=time_limit, improve=improve, seed=seed, starts=starts,
                        samples=samples)
    if jobs is None:
        from .._pool import usable_cores

        jobs = usable_cores()
    if isinstance(jobs, bool) or not isinstance(jobs, int) or jobs < 1:
        raise InputError(f"jobs must be an integer >= 1, got {jobs!r}")
    check_output(out, "out", kind="directory", required=True)
    items = find_requests(directory, out)
    make_directory(out, "out")
    if not os.access(out, os.W_OK | os.X_OK):
        raise InputError(f"out: directory {out!r} is not writable")
    text = options_text(opts.as_dict())
    with BatchIndex(out) as index:
        rows = index.rows()
        todo = [it for it in items if not _done(rows.get(it.request), it, text, out)]
        summary = BatchSummary(ran=len(todo), skipped=len(items) - len(todo),
                               out=os.path.abspath(out))

        def written(row: BatchRow) -> None:
            rows[row.request] = row
            if on_row is not None:
                on_row(row)

        _run(todo, opts, text, out, index, jobs, scheduler, progress, written)
    summary.rows = [rows[it.request] for it in items]
    summary.wall_time_s = time.perf_counter() - t0
    return summary


def _done(row: BatchRow | None, item: _Item, text: str, out: str) -> bool:
    return item.refused is None and finished(row, item.sha256, text) and (
        row.answer is None or os.path.isfile(os.path.join(out, row.answer)))


def _run(todo: list[_Item], opts: BatchOptions, text: str, out: str, index: BatchIndex,
         jobs: int, scheduler, progress: bool, written: Callable[[BatchRow], None]) -> None:
    """Plan ``todo``; ``written(row)`` as each answer and its row are written (in this
    process, at most one finished request held unwritten: an interrupt loses none)."""
    from ..progress import progress_bar
    from .runner import Pool

    refused = [it for it in todo if it.refused is not None]
    work = [it for it in todo if it.refused is None]
    for it in refused:
        written(_write(it, {"outcome": "bad-input", "message": it.refused,
                            "duration": None, "wall_time_s": 0.0, "document": None},
                       text, out, index))
    if not work:
        return
    options = opts.as_dict()
    with Pool(min(jobs, len(work)), scheduler) as pool, \
            progress_bar(len(work), "requests", progress) as bar:
        pending: dict = {}
        nxt = 0
        in_flight = 1 if pool.kind == "inline" else 2 * pool.jobs
        while nxt < len(work) or pending:
            while nxt < len(work) and len(pending) < in_flight:
                it = work[nxt]
                pending[pool.submit_call(plan_file, it.path, it.text, options)] = it
                nxt += 1
            done, _ = pool.wait(pending)
            for fut in sorted(done, key=lambda f: pending[f].request):
                it = pending.pop(fut)
                row = _write(it, fut.result(), text, out, index)
                bar.advance(row.outcome == "certified")
                written(row)


def _write(item: _Item, answer: dict, text: str, out: str, index: BatchIndex) -> BatchRow:
    """Write ``answer``'s document (atomically), then its row; a request without a
    document loses any answer an earlier version of its file had (unless its name is
    another file's)."""
    from ..files.atomic import write_json
    from ..files.outputs import writing

    path = os.path.join(out, item.name + ".json")
    doc = answer["document"]
    if doc is not None:
        with writing(path, "out"):
            write_json(path, doc)
    elif item.refused is None and os.path.isfile(path):
        os.unlink(path)
    row = BatchRow(request=item.request, name=item.name, file=item.path,
                   sha256=item.sha256, options=text,
                   outcome=answer["outcome"], duration=answer["duration"],
                   wall_time_s=answer["wall_time_s"], message=answer["message"],
                   answer=None if doc is None else os.path.basename(path),
                   finished_at=time.time())
    index.record(row)
    return row


__all__ = ["INDEX_NAME", "BatchOptions", "BatchSummary", "find_requests", "plan_file",
           "solve_batch"]
