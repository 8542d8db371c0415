"""strongarm serve end to end: a real server on a loopback port (one per module), asked
over HTTP. Cheap: the built-in RR arm, 2 starts, improve false, 11 samples; one worker,
no queue, and a fault-injection sleep in every job (STRONGARM_SERVE_TEST_SLEEP) so that a
job is certainly running when a test fills the queue, passes a time limit or kills the
worker. No timing assertions: every wait below is a bound on a hang, not a measurement."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import threading
import time
import urllib.error
import urllib.request
from pathlib import Path

import pytest

pytest.importorskip("fastapi")
pytest.importorskip("uvicorn")
pytest.importorskip("prometheus_client")

import strongarm as sa  # noqa: E402

SRC = str(Path(sa.__file__).resolve().parent.parent)
TOKEN = "test-token-0123456789abcdef"
SLEEP = 1.0  # s every job sleeps first (fault injection, see the module docstring)


def _env(**more) -> dict:
    env = dict(os.environ, PYTHONPATH=SRC + os.pathsep + os.environ.get("PYTHONPATH", ""))
    env.update(more)
    return env


@pytest.fixture(scope="module")
def server(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("serve")
    token = tmp / "token"
    token.write_text(TOKEN)
    proc = subprocess.Popen(
        [sys.executable, "-m", "strongarm.serve", "--port", "0", "--workers", "1",
         "--queue", "0", "--grace", "0.1", "--max-time", "30", "--max-body", "200000",
         "--token-file", str(token)],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
        env=_env(STRONGARM_SERVE_TEST_SLEEP=str(SLEEP)))
    line = proc.stdout.readline()  # "strongarm serve: ready on http://127.0.0.1:PORT (...)"
    if "ready on" not in line:
        proc.kill()
        pytest.fail(f"the server did not start: {line!r} {proc.stderr.read()[-2000:]}")
    url = line.split("ready on ")[1].split()[0]
    yield {"url": url, "proc": proc, "tmp": tmp}
    if proc.poll() is None:
        proc.send_signal(signal.SIGTERM)
        proc.wait(60)


def call(server, route: str, body=None, token: str | None = TOKEN, raw: bytes | None = None):
    """(status, JSON answer, headers) of one request."""
    data = raw if raw is not None else (None if body is None else json.dumps(body).encode())
    headers = {"content-type": "application/json"}
    if token:
        headers["authorization"] = f"Bearer {token}"
    req = urllib.request.Request(server["url"] + route, data=data, headers=headers)
    try:
        with urllib.request.urlopen(req, timeout=60) as r:
            return r.status, json.loads(r.read()), {k.lower(): v for k, v in r.headers.items()}
    except urllib.error.HTTPError as err:
        return err.code, json.loads(err.read()), {k.lower(): v for k, v in err.headers.items()}


def rr_request() -> dict:
    robot = sa.PlanarRR()
    limits = sa.Limits.percent_of_static(robot, [50, 75])
    return sa.Request(robot, sa.paper_task("T1"), limits, n_splines=6).to_dict()


OPTIONS = {"improve": False, "samples": 11, "starts": 2, "seed": 0}


def bad_task_body(rid: str) -> dict:
    """A request refused by the worker (422) after its sleep: cheap and certainly busy."""
    req = rr_request()
    req["task"] = {"start_position": [0.0, 0.0]}
    return {"request": req, "id": rid}


def wait_busy(server) -> None:
    for _ in range(400):
        if call(server, "/v1/health")[1]["busy"]:
            return
        time.sleep(0.01)
    pytest.fail("the job never started")


def in_thread(fn, *args) -> tuple[threading.Thread, list]:
    out: list = []
    t = threading.Thread(target=lambda: out.append(fn(*args)))
    t.start()
    return t, out


# ---------------------------------------------------------------------- answers
def test_plan_answers_the_document_and_a_retry_the_same_one(server):
    body = {"request": rr_request(), "options": OPTIONS, "id": "plan-1"}
    status, doc, _ = call(server, "/v1/plan", body)
    assert status == 200, doc
    assert doc["format"] == "strongarm.trajectory/1" and doc["success"] is True
    assert len(doc["t"]) == 11
    again = call(server, "/v1/plan", body)  # same id: the same answer, not a second plan
    assert again[0] == 200 and again[1] == doc
    metrics = urllib.request.urlopen(urllib.request.Request(
        server["url"] + "/metrics", headers={"authorization": f"Bearer {TOKEN}"})).read()
    assert b"strongarm_replayed_total 1.0" in metrics
    assert b'strongarm_requests_total{route="plan",status="200"} 2.0' in metrics
    other = call(server, "/v1/plan", {**body, "options": {**OPTIONS, "seed": 1}})
    assert other[0] == 409 and "plan-1" in other[1]["error"]


def test_the_client_returns_the_library_result(server):
    client = sa.Client(server["url"], token=TOKEN)
    res = client.plan(sa.Request.from_dict(rr_request()), request_id="plan-1", **OPTIONS)
    assert isinstance(res, sa.SavedResult) and res.success
    assert res.trajectory is not None and res.q.shape == (11, 2)
    report = client.verify(res.data, rr_request(), request_id="verify-1")
    assert report["passed"] is True
    with pytest.raises(sa.InputError, match="options.samples"):
        client.plan(rr_request(), samples=1)


def test_health_schema_and_metrics(server):
    status, health, _ = call(server, "/v1/health", token=None)
    assert status == 200 and health["workers"] == 1 and health["queue"] == 0
    req = urllib.request.Request(server["url"] + "/v1/schema",
                                 headers={"authorization": f"Bearer {TOKEN}"})
    schema = json.loads(urllib.request.urlopen(req).read())
    assert schema["properties"]["request"]["properties"]["format"]["const"] == \
        "strongarm.request/1"
    assert set(schema["properties"]["options"]["properties"]) == {
        "time_limit", "improve", "seed", "samples", "starts", "robustness"}


@pytest.mark.slow  # the payload NLP: a few seconds
def test_payload_answers_the_payload_document(server):
    body = {"request": rr_request(), "options": {"starts": 2, "samples": 11}, "id": "pay-1"}
    status, doc, _ = call(server, "/v1/payload", body)
    assert status == 200 and doc["format"] == "strongarm.questions.payload/1", doc


# ---------------------------------------------------------------------- bad input
@pytest.mark.parametrize("raw,status,named", [
    (b'{"request": {"format"', 400, "not valid JSON"),
    (b'{"request": {"x": NaN}}', 400, "NaN"),
    (b'[1, 2]', 400, "must be a JSON object"),
    (b'{"request": {}, "options": {"time_limit": -1}}', 422, "options.time_limit"),
    (b'{"request": {}, "options": {"speed": 1}}', 422, "options: unknown field"),
    (b'{"request": {}, "wat": 1}', 422, "body: unknown field"),
    (b'{"options": {}}', 422, "request"),
])
def test_bad_bodies_are_refused_naming_the_field(server, raw, status, named):
    got = call(server, "/v1/plan", raw=raw)
    assert got[0] == status and named in got[1]["error"], got


def test_a_bad_request_gets_the_libraries_message(server):
    body = {"request": {**rr_request(), "n_splines": 1}}
    status, answer, _ = call(server, "/v1/plan", body)
    assert status == 422
    with pytest.raises(sa.InputError) as err:  # the message the library (and CLI) gives
        sa.Request.from_dict(body["request"])
    assert answer["error"] == str(err.value)


def test_a_body_too_large_is_413(server):
    got = call(server, "/v1/plan", raw=b'{"request": "' + b"x" * 300_000 + b'"}')
    assert got[0] == 413 and "body" in got[1]["error"]


def test_a_token_is_needed_when_the_server_has_one(server):
    got = call(server, "/v1/plan", {"request": rr_request()}, token=None)
    assert got[0] == 401 and "bearer token" in got[1]["error"]
    assert call(server, "/v1/health", token=None)[0] == 200


def test_a_moveit_body_is_read_as_the_moveit_files_are(server):
    import yaml

    folder = Path(__file__).parents[1] / "data" / "mbm" / "box_panda"
    mpr = yaml.safe_load((folder / "request0001.yaml").read_text())
    del mpr["start_state"]["joint_state"]["position"][0]  # one joint short
    body = {"moveit": {"robot": {"kind": "urdf", "urdf": "example:panda"},
                       "motion_plan_request": mpr,
                       "planning_scene": yaml.safe_load((folder / "scene0001.yaml")
                                                        .read_text())}}
    status, answer, _ = call(server, "/v1/plan", body)
    assert status == 422 and "MotionPlanRequest" in answer["error"], answer
    both = call(server, "/v1/plan", {**body, "request": rr_request()})
    assert both[0] == 422 and "not both" in both[1]["error"]


@pytest.mark.slow  # a Panda plan in a MotionBenchMaker box: a few seconds
def test_a_moveit_body_plans_in_its_scene(server):
    import yaml

    folder = Path(__file__).parents[1] / "data" / "mbm" / "box_panda"
    robot = {"kind": "urdf", "urdf": "example:panda",
             "joints": [f"panda_joint{i}" for i in range(1, 8)],
             "payload": {"mass": 3.0, "frame": "panda_hand_tcp"}}
    body = {"moveit": {"robot": robot, "margin": 0.0,
                       "motion_plan_request": yaml.safe_load(
                           (folder / "request0001.yaml").read_text()),
                       "planning_scene": yaml.safe_load((folder / "scene0001.yaml")
                                                        .read_text())},
            "options": {"improve": False, "samples": 11}}
    status, doc, _ = call(server, "/v1/plan", body)
    assert status == 200 and doc["success"] is True, doc
    assert doc["moveit"]["scene"] == "PlanningScene (JSON body)"


# ---------------------------------------------------------------------- access
def test_a_request_naming_a_server_file_is_refused_and_reads_nothing(server):
    sentinel = server["tmp"] / "sentinel.urdf"
    sentinel.write_text((Path(__file__).parents[2] / "examples" / "planar3.urdf").read_text())
    past = time.time() - 3 * 86400
    os.utime(sentinel, (past, past))  # a read would move the access time (relatime)
    for src in (str(sentinel), "../" + sentinel.name, f"file://{sentinel}"):
        req = {**rr_request(), "robot": {"kind": "urdf", "urdf": src}}
        status, answer, _ = call(server, "/v1/plan", {"request": req})
        assert status == 400 and "request.robot.urdf" in answer["error"] and src in \
            answer["error"], answer
    text = '<robot name="r"><link name="a"><visual><geometry><mesh filename="{}"/>' \
           '</geometry></visual></link></robot>'
    for mesh in (str(sentinel), "package://example-robot-data/../../../../etc/passwd",
                 f"package://{sentinel}", "meshes/a.stl"):
        req = {**rr_request(), "robot": {"kind": "urdf", "urdf_text": text.format(mesh)}}
        status, answer, _ = call(server, "/v1/plan", {"request": req})
        assert status == 400 and "request.robot.urdf_text: mesh" in answer["error"], answer
    assert os.stat(sentinel).st_atime == pytest.approx(past, abs=1.0)


def test_beyond_loopback_the_server_wants_a_token():
    proc = subprocess.run([sys.executable, "-m", "strongarm.serve", "--host", "0.0.0.0",
                           "--port", "0"], capture_output=True, text=True, timeout=60,
                          env=_env())
    assert proc.returncode == 2 and "--token-file" in proc.stderr


# ---------------------------------------------------------------------- load and faults
def test_past_the_queue_503_at_once(server):
    t, out = in_thread(call, server, "/v1/plan", bad_task_body("busy-1"))
    wait_busy(server)
    status, answer, headers = call(server, "/v1/plan", bad_task_body("busy-2"))
    t.join(60)
    assert status == 503 and "retry-after" in headers and "queue" in answer["error"]
    assert out[0][0] == 422  # the admitted one was answered


def test_a_retry_while_the_first_runs_waits_for_the_same_job(server):
    # one worker, no queue: a second job would be a 503; the retry joins the first instead
    t, out = in_thread(call, server, "/v1/plan", bad_task_body("same-1"))
    wait_busy(server)
    status, answer, _ = call(server, "/v1/plan", bad_task_body("same-1"))
    t.join(60)
    assert status == 422 and (status, answer) == out[0][:2]


def test_the_client_retries_a_503_after_retry_after(server):
    t, out = in_thread(call, server, "/v1/plan", bad_task_body("busy-3"))
    wait_busy(server)
    bad = bad_task_body("x")["request"]
    with pytest.raises(sa.InputError, match="end_position"):  # a 503 first, then served
        sa.Client(server["url"], token=TOKEN, retries=3).plan(bad)
    t.join(60)
    with pytest.raises(sa.ServiceError, match="HTTP 503") as err:
        t, out = in_thread(call, server, "/v1/plan", bad_task_body("busy-4"))
        wait_busy(server)
        sa.Client(server["url"], token=TOKEN, retries=0).plan(bad)
    t.join(60)
    assert err.value.status == 503 and err.value.retry_after == 1


def test_past_the_time_limit_504_saying_what_was_tried(server):
    body = {"request": rr_request(), "options": {**OPTIONS, "time_limit": 0.2}}
    status, answer, _ = call(server, "/v1/plan", body)
    assert status == 504, answer
    assert "time limit of 0.2 s" in answer["error"] and "stopped and replaced" in \
        answer["error"]
    assert call(server, "/v1/plan", bad_task_body("after-504"))[0] == 422  # served again


def test_a_killed_worker_fails_only_its_request_and_is_replaced(server):
    pid = call(server, "/v1/health")[1]["worker_pids"][0]
    t, out = in_thread(call, server, "/v1/plan", bad_task_body("killed-1"))
    wait_busy(server)
    os.kill(pid, signal.SIGKILL)
    t.join(60)
    status, answer, _ = out[0]
    assert status == 500 and "killed-1" in answer["error"] and "SIGKILL" in answer["error"]
    body = {"request": rr_request(), "options": OPTIONS, "id": "after-kill"}
    status, doc, _ = call(server, "/v1/plan", body)
    assert status == 200 and doc["success"] is True
    health = call(server, "/v1/health")[1]
    assert health["ready"] == 1 and health["worker_pids"][0] != pid


def test_a_client_that_goes_away_cancels_its_request(server):
    import socket
    from urllib.parse import urlparse

    replaced = call(server, "/v1/health")[1]["replaced"]
    # a job of many seconds (the cancel stops it long before), so a loaded machine's late
    # notice of the disconnection still finds it running
    body = json.dumps({"request": rr_request(), "id": "gone-1",
                       "options": {**OPTIONS, "starts": 5000, "time_limit": 25}}).encode()
    where = urlparse(server["url"])
    with socket.create_connection((where.hostname, where.port)) as sock:
        sock.sendall(b"POST /v1/plan HTTP/1.1\r\nHost: x\r\nContent-Type: application/json"
                     b"\r\nAuthorization: Bearer " + TOKEN.encode() +
                     b"\r\nContent-Length: " + str(len(body)).encode() + b"\r\n\r\n" + body)
        wait_busy(server)
    for _ in range(1000):  # its worker stopped (and replaced) long before the job's end
        health = call(server, "/v1/health")[1]
        if health["replaced"] > replaced:
            break
        time.sleep(0.01)
    assert health["replaced"] == replaced + 1
    assert call(server, "/v1/plan", bad_task_body("after-gone"))[0] == 422


def test_sigterm_drains_the_request_in_flight_and_exits(server):
    proc = server["proc"]
    t, out = in_thread(call, server, "/v1/plan", bad_task_body("draining-1"))
    wait_busy(server)
    proc.send_signal(signal.SIGTERM)
    t.join(60)
    assert out[0][0] == 422  # finished, not cut
    assert proc.wait(60) == 0
