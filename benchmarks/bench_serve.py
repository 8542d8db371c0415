"""The planning service under load and faults: MotionBenchMaker over HTTP vs in-process warm.

Every problem of ``--problems DIR`` in range is posed as :mod:`bench_mbm` poses it (a spec
naming the two MoveIt files; the Panda with 3 kg at ``panda_hand_tcp``; default settings
but ``improve: false`` and seed 0) and read into a :class:`strongarm.Request` here. Then:

1. **in-process warm**: one process, one problem of warm-up, then every problem through
   ``sa.solve(request, improve=False, seed=0, jobs=1)`` (a worker's own call), timed;
2. **HTTP**: a ``strongarm serve`` on a loopback port (``--workers``, queue 16), every
   problem sent by 1, 2 and 8 concurrent clients (each with its own id): latency
   p50/p95/p99 of the admitted requests, 503s, throughput; every document compared with
   the in-process one but for wall times;
3. **soak**: ``--soak`` requests at most (and ``--soak-time`` s at most) from 4 clients,
   10 % hostile (truncated JSON, NaN, an unknown joint, a body past the size bound, an
   impossible task), 10 % retries of an earlier id; counted: answers lost (no answer),
   duplicated (a retry answered differently), wrong (a 200 whose plan the client's own
   ``sa.verify`` does not pass, or a hostile body not refused with a 4xx naming its field);
4. **faults**: a worker killed (SIGKILL) mid-request -- its request a 500, the next one
   served, the time until the pool is back to size; SIGTERM mid-load -- what the in-flight
   requests got, and the time to exit.

Also the memory of a world: a worker's RSS (``/proc/PID/status``) idle, after its first
problem and after each further world. Loopback only; every loop bounded in count and time.

Usage::

    PYTHONPATH=src .venv/bin/python benchmarks/bench_serve.py --problems /tmp/mbm/problems
        [--first 1 --last 2] [--only box,cage] [--workers 2] [--soak 60 --soak-time 180]
"""

from __future__ import annotations

import argparse
import json
import os
import re
import signal
import subprocess
import sys
import tempfile
import threading
import time
import urllib.error
import urllib.request
import uuid
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np
from bench_mbm import _spec, problems

WALL = {"wall_time_s", "robustness_wall_time_s"}
TIMED = re.compile(r"in [0-9.]+ s\b")
OPTIONS = {"improve": False, "seed": 0}


def requests_of(root: Path, only, first: int, last: int, work: Path) -> list[tuple[str, object]]:
    import strongarm as sa

    out = []
    for k, (scenario, num, req, scene) in enumerate(problems(root, only, first, last)):
        folder = work / f"p{k}"
        folder.mkdir()
        try:
            out.append((f"{scenario}/{num}",
                        sa.load_spec(_spec(folder, req, scene, 3.0)).request()))
        except ValueError as err:  # InputError too: a goal beyond this Panda's limits
            print(f"  {scenario}/{num} left out: {str(err)[-100:]}", flush=True)
    return out


def quantiles(xs) -> str:
    if not xs:
        return "n/a"
    p = np.percentile(xs, [50, 95, 99])
    return f"p50 {p[0]:.3f} s, p95 {p[1]:.3f} s, p99 {p[2]:.3f} s"


def bare(d):
    """A document without what measures time (walls, phases, "certified in 0.56 s")."""
    if isinstance(d, dict):
        return {k: bare(v) for k, v in d.items()
                if k not in WALL and not k.endswith("wall_s") and k != "phases_s"}
    if isinstance(d, list):
        return [bare(v) for v in d]
    if isinstance(d, str):
        return TIMED.sub("in _ s", d)
    return d


def differences(a, b, path: str = "") -> list[str]:
    """Where two documents differ, besides what measures time."""
    a, b = bare(a), bare(b)
    if isinstance(a, dict) and isinstance(b, dict):
        return [d for k in sorted(set(a) | set(b))
                for d in differences(a.get(k), b.get(k), f"{path}.{k}")]
    if isinstance(a, list) and isinstance(b, list) and len(a) == len(b):
        return [d for i, (u, v) in enumerate(zip(a, b, strict=True))
                for d in differences(u, v, f"{path}[{i}]")]
    return [] if a == b else [f"{path}: {str(a)[:60]} | {str(b)[:60]}"]


# ---------------------------------------------------------------------- the server
def start_server(workers: int, queue: int, max_body: int | None = None,
                 warm: Path | None = None) -> tuple:
    cmd = [sys.executable, "-m", "strongarm.serve", "--port", "0", "--workers", str(workers),
           "--queue", str(queue)] + ([] if max_body is None else ["--max-body", str(max_body)])
    cmd += [] if warm is None else ["--warm", str(warm)]
    t0 = time.perf_counter()
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, text=True)
    line = proc.stdout.readline()
    if "ready on" not in line:
        proc.kill()
        raise SystemExit(f"the server did not start: {line!r}")
    return proc, line.split("ready on ")[1].split()[0], time.perf_counter() - t0


TIMINGS: dict[bytes, dict[str, float]] = {}  # an answer's Server-Timing (ms), by its bytes


def post(url: str, route: str, body: bytes, timeout: float = 120.0) -> tuple[int, bytes]:
    req = urllib.request.Request(url + route, data=body,
                                 headers={"content-type": "application/json"})
    try:
        with urllib.request.urlopen(req, timeout=timeout) as r:
            text = r.read()
            timing = r.headers.get("Server-Timing") or ""
            TIMINGS[text] = {k: float(v) for k, v in re.findall(r"(\w+);dur=([0-9.]+)",
                                                                 timing)}
            return r.status, text
    except urllib.error.HTTPError as err:
        return err.code, err.read()
    except (urllib.error.URLError, OSError) as err:
        return 0, str(err).encode()


def health(url: str) -> dict:
    with urllib.request.urlopen(url + "/v1/health", timeout=10) as r:
        return json.loads(r.read())


def rss_mb(pid: int) -> float:
    for line in Path(f"/proc/{pid}/status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            return int(line.split()[1]) / 1024
    return float("nan")


def body_of(request, rid: str | None = None) -> bytes:
    from strongarm.files.inline import request_body

    return json.dumps({"request": request_body(request), "options": OPTIONS,
                       "id": rid or uuid.uuid4().hex}).encode()


# ---------------------------------------------------------------------- the runs
def in_process(reqs) -> tuple[list[float], dict]:
    import strongarm as sa

    rss = [rss_mb(os.getpid())]
    try:
        sa.solve(reqs[0][1], jobs=1, **OPTIONS)  # warm-up, not counted
    except sa.InputError:
        pass
    rss.append(rss_mb(os.getpid()))
    walls, docs = [], {}
    for name, r in list(reqs):
        t0 = time.perf_counter()
        try:
            res = sa.solve(r, jobs=1, **OPTIONS)
        except sa.InputError as err:  # an invalid problem (its end in collision): left out
            print(f"  {name} left out: {str(err)[:100]}", flush=True)
            reqs.remove((name, r))
            continue
        docs[name] = res.to_dict()  # the document (its robustness check included) is the
        walls.append(time.perf_counter() - t0)  # answer, here as over HTTP
        rss.append(rss_mb(os.getpid()))
    print(f"in-process RSS: {rss[0]:.0f} MB with the problems read, {rss[1]:.0f} MB after "
          f"the first plan (imports, kernels, its world), then "
          f"{', '.join(f'{x:.0f}' for x in rss[2:])} MB after each further world "
          f"({(rss[-1] - rss[1]) / max(1, len(rss) - 2):.1f} MB per world)", flush=True)
    return walls, docs


def over_http(url: str, reqs, clients: int, local: dict) -> dict:
    bodies = [(name, body_of(r)) for name, r in reqs]
    lat, statuses, same, queue, worker = [], [], 0, [], []

    def one(item):
        name, body = item
        t0 = time.perf_counter()
        status, text = post(url, "/v1/plan", body)
        return name, status, text, time.perf_counter() - t0

    t0 = time.perf_counter()
    with ThreadPoolExecutor(clients) as ex:
        for name, status, text, wall in ex.map(one, bodies):
            statuses.append(status)
            if status == 200:
                lat.append(wall)
                timing = TIMINGS.pop(text, {})
                queue.append(timing.get("queue", np.nan) / 1e3)
                worker.append(timing.get("worker", np.nan) / 1e3)
                from strongarm.files.atomic import json_values

                equal = bare(json.loads(text)) == bare(json_values(local[name]))
                same += equal
                if not equal:
                    print(f"    {name}: the document differs: "
                          f"{differences(json.loads(text), json_values(local[name]))[:4]}")
    total = time.perf_counter() - t0
    return {"clients": clients, "lat": lat, "statuses": statuses, "same": same,
            "queue": queue, "worker": worker,
            "throughput": len(lat) / total, "total_s": total}


HOSTILE = ("truncated", "nan", "unknown_joint", "huge", "impossible")


def hostile_body(kind: str, request, max_body: int) -> tuple[bytes, str]:
    """A hostile body and what its refusal must name."""
    good = json.loads(body_of(request))
    if kind == "truncated":
        return json.dumps(good).encode()[:200], "not valid JSON"
    if kind == "nan":
        return json.dumps(good).replace('"seed": 0', '"seed": NaN').encode(), "NaN"
    if kind == "unknown_joint":
        good["request"]["robot"]["fixed"] = {"no_such_joint": 0.0}
        return json.dumps(good).encode(), "no_such_joint"
    if kind == "huge":
        return b'{"request": "' + b"x" * (max_body + 10) + b'"}', "body"
    good["request"]["task"]["end_position"] = [9.0] * 7  # far outside the joint limits
    return json.dumps(good).encode(), "end_position"


def soak(url: str, reqs, count: int, seconds: float, max_body: int) -> dict:
    import strongarm as sa
    from strongarm.files.results import result_of_document

    rng = np.random.default_rng(0)
    plan = []
    for k in range(count):
        u = rng.random()
        if u < 0.10:
            plan.append(("hostile", HOSTILE[k % len(HOSTILE)], reqs[k % len(reqs)]))
        elif u < 0.20 and k > 4:
            plan.append(("retry", None, None))
        else:
            plan.append(("plan", None, reqs[k % len(reqs)]))
    answered: dict[str, bytes] = {}
    lock = threading.Lock()
    n = {"lost": 0, "duplicated": 0, "wrong": 0, "ok": 0, "busy": 0, "refused": 0,
         "timeout": 0, "not_certified": 0, "sent": 0}
    end = time.monotonic() + seconds

    def one(item):
        if time.monotonic() > end:
            return
        kind, what, named = item
        n["sent"] += 1
        if kind == "hostile":
            body, must = hostile_body(what, named[1], max_body)
            status, text = post(url, "/v1/plan", body)
            msg = json.loads(text).get("error", "") if text.startswith(b"{") else ""
            good = 400 <= status < 500 and must in msg
            with lock:
                n["refused" if good else "wrong"] += 1
                if not good:
                    n.setdefault("wrong_detail", []).append((what, status, msg[:120]))
            return
        if kind == "retry":
            with lock:
                if not answered:
                    return
                rid = list(answered)[int(rng.integers(len(answered)))]
                first, body = answered[rid]
            status, text = post(url, "/v1/plan", body)
            with lock:
                n["duplicated"] += status != 200 or text != first
            return
        name, request = named
        rid = uuid.uuid4().hex
        body = body_of(request, rid)
        status, text = post(url, "/v1/plan", body)
        if status == 0:
            n["lost"] += 1
        elif status == 503:
            n["busy"] += 1
        elif status == 504:
            n["timeout"] += 1
        elif status != 200:
            n["wrong"] += 1
            n.setdefault("wrong_detail", []).append((name, status, text[:120]))
        else:
            saved = result_of_document(json.loads(text), "answer")
            if saved.success:
                report = sa.verify(request, trajectory=saved.trajectory)
                ok = bool(report.passed)
            else:
                ok = True  # a valid request without a verified plan: no plan to check
                n["not_certified"] += 1
            with lock:
                n["ok" if ok else "wrong"] += 1
                answered[rid] = (text, body)

    t0 = time.perf_counter()
    with ThreadPoolExecutor(4) as ex:
        list(ex.map(one, plan))
    n["wall_s"] = round(time.perf_counter() - t0, 1)
    return n


def kill_run(url: str, reqs) -> dict:
    """SIGKILL a worker mid-request: its request's status, the next one's, the refill."""
    before = health(url)
    results = {}
    bodies = [body_of(r) for _, r in reqs[:2]]
    t = threading.Thread(target=lambda: results.update(first=post(url, "/v1/plan",
                                                                  bodies[0])))
    t.start()
    for _ in range(500):
        if health(url)["busy"]:
            break
        time.sleep(0.01)
    h = health(url)
    pid = next((p for p, b in zip(h["worker_pids"], h["worker_busy"], strict=True) if b),
               before["worker_pids"][0])
    os.kill(pid, signal.SIGKILL)
    t0 = time.perf_counter()
    t.join(120)
    refill = None
    while time.perf_counter() - t0 < 30:
        h = health(url)
        if h["ready"] == h["workers"] and pid not in h["worker_pids"]:
            refill = time.perf_counter() - t0
            break
        time.sleep(0.02)
    status, text = results.get("first", (None, b""))
    nxt = post(url, "/v1/plan", bodies[1])[0]
    busy_pid_killed = json.loads(text).get("error", "")[:160] if status != 200 else ""
    return {"killed_request": status, "message": busy_pid_killed, "next_request": nxt,
            "refill_s": refill}


def sigterm_run(proc, url: str, reqs, clients: int = 4) -> dict:
    """SIGTERM while ``clients`` requests are in flight: what each got, the exit time."""
    bodies = [body_of(r) for _, r in reqs[:clients]]
    with ThreadPoolExecutor(clients) as ex:
        futs = [ex.submit(post, url, "/v1/plan", b) for b in bodies]
        for _ in range(500):
            if health(url)["busy"]:
                break
            time.sleep(0.01)
        t0 = time.perf_counter()
        proc.send_signal(signal.SIGTERM)
        statuses = [f.result()[0] for f in futs]
    late = post(url, "/v1/plan", bodies[0], timeout=5)[0]
    code = proc.wait(120)
    return {"in_flight": statuses, "after_sigterm": late, "exit_code": code,
            "exit_s": time.perf_counter() - t0}




def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--problems", type=Path, default=Path("/tmp/mbm/problems"))
    ap.add_argument("--only", default="")
    ap.add_argument("--first", type=int, default=1)
    ap.add_argument("--last", type=int, default=1)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--clients", default="1,2,8")
    ap.add_argument("--soak", type=int, default=60)
    ap.add_argument("--soak-time", type=float, default=180.0)
    args = ap.parse_args()
    only = set(args.only.split(",")) - {""}
    work = Path(tempfile.mkdtemp(prefix="bench-serve-"))
    reqs = requests_of(args.problems, only, args.first, args.last, work)
    print(f"{len(reqs)} MotionBenchMaker problems; load {os.getloadavg()[0]:.2f} on "
          f"{os.cpu_count()} cores", flush=True)
    walls, local = in_process(reqs)  # drops the invalid problems from reqs
    print(f"in-process warm (1 client, jobs=1): {quantiles(walls)}; "
          f"{len(walls) / sum(walls):.2f} plans/s", flush=True)
    max_body = 2_000_000
    cold = start_server(args.workers, 16, max_body)  # to ready, nothing warmed
    cold[0].send_signal(signal.SIGTERM)
    cold[0].wait(60)
    # warmed as the in-process run is: its warm-up problem planned once by every worker
    proc, url, ready_s = start_server(args.workers, 16, max_body, work / "p0" / "spec.toml")
    print(f"server ready in {cold[2]:.2f} s ({args.workers} workers, queue 16); with "
          f"--warm of one problem in {ready_s:.2f} s", flush=True)
    pid = health(url)["worker_pids"][0]
    idle = rss_mb(pid)
    rows = []
    for c in [int(x) for x in args.clients.split(",")]:
        r = over_http(url, reqs, c, local)
        rows.append(r)
        n503 = sum(s == 503 for s in r["statuses"])
        print(f"HTTP {c} client(s): {quantiles(r['lat'])}; {r['throughput']:.2f} plans/s; "
              f"{len(r['lat'])}/{len(reqs)} answered 200, {n503} x 503, other "
              f"{[s for s in r['statuses'] if s not in (200, 503)]}; documents equal to "
              f"in-process but walls: {r['same']}/{len(r['lat'])}", flush=True)
        print(f"    of which waiting for a worker: {quantiles(r['queue'])}; the worker's "
              f"own time: {quantiles(r['worker'])}", flush=True)
    one = rows[0]["lat"]
    if one and walls:
        around = np.nanmedian(np.array(one) - np.array(rows[0]["worker"]))
        print(f"overhead per request at 1 client: HTTP p50 - in-process p50 "
              f"{(np.median(one) - np.median(walls)) * 1e3:+.0f} ms (two runs apart in time "
              f"on a shared machine); median of (HTTP latency - the worker's own time) "
              f"{around * 1e3:.1f} ms (transport, JSON, queue)", flush=True)
    print(f"worker RSS: idle {idle:.0f} MB before the first world, {rss_mb(pid):.0f} MB "
          f"after {len(reqs)} worlds (its LRU keeps {min(8, len(reqs))}) ", flush=True)
    s = soak(url, reqs, args.soak, args.soak_time, max_body)
    print(f"soak: {s}", flush=True)
    k = kill_run(url, reqs)
    print(f"fault, worker killed mid-request: {k}", flush=True)
    t = sigterm_run(proc, url, reqs)
    print(f"fault, SIGTERM mid-load: {t}", flush=True)


if __name__ == "__main__":
    main()
