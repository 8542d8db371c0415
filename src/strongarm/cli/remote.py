"""``strongarm solve --server URL``: the plan asked of a ``strongarm serve``.

The request is built here exactly as for a local run (spec, MoveIt files, options), sent
with its files inline (a URDF file as its text: the server reads no path), and the
answer -- the same document a local run writes -- checked as ``load_result`` checks a
file, then written and summarised like a local run. Exit codes as a local run's: 0 a
verified plan, 1 none (a 504: the time limit passed on the server), 2 bad input (the
server's 400/409/413/422 message, naming the field); 3 when the server cannot answer
(unreachable, busy past its retries, a worker died).
"""

from __future__ import annotations

import json
import time
import urllib.error
import urllib.request
import uuid

from ._args import InputError

ROUTE = "/v1/plan"
RETRIES = 2  # a 503 (queue full) is retried after Retry-After, with the same id
NOT_SENT = {"solver": "sqp", "init": "seeded", "transcription": "auto", "jit": False,
            "jobs": None}  # options the server's workers decide


class Unanswered(RuntimeError):
    """The server could not answer (the message says why); ``status`` 504 or other."""

    def __init__(self, status: int, message: str):
        super().__init__(message)
        self.status = status


def check_remote_args(args) -> None:
    """Refuse options a server does not take (named)."""
    for name, default in NOT_SENT.items():
        if getattr(args, name, default) != default:
            flag = "--" + name.replace("_", "-")
            raise InputError(f"{flag} is not sent to a server (its workers choose); leave it "
                             f"out with --server")


def plan_remote(args, request):
    """The server's answer to ``request`` as a result object (``SavedResult``)."""
    from ..files.inline import request_body
    from ..files.results import result_of_document

    options = {"improve": args.improve, "seed": args.seed, "samples": args.samples,
               "starts": args.starts, "time_limit": args.time_limit,
               "robustness": False if args.no_robustness else None}
    body = {"request": request_body(request), "id": uuid.uuid4().hex,
            "options": {k: v for k, v in options.items() if v is not None}}
    url = args.server.rstrip("/")
    doc = json.loads(_post(url + ROUTE, body, args.time_limit))
    return result_of_document(doc, f"the answer of {url}")


def _post(url: str, body: dict, time_limit: float | None) -> bytes:
    data = json.dumps(body, allow_nan=False).encode()
    for attempt in range(RETRIES + 1):
        req = urllib.request.Request(url, data=data,
                                     headers={"content-type": "application/json"})
        try:
            with urllib.request.urlopen(req, timeout=None if time_limit is None
                                        else time_limit + 30.0) as r:
                return r.read()
        except urllib.error.HTTPError as err:
            message = _message(err)
            if err.code == 503 and attempt < RETRIES:
                time.sleep(min(float(err.headers.get("Retry-After") or 1), 30.0))
                continue
            if err.code in (400, 409, 413, 422):
                raise InputError(f"the server refused the request: {message}") from None
            raise Unanswered(err.code, f"{url}: HTTP {err.code}: {message}") from None
        except (urllib.error.URLError, OSError) as err:
            raise Unanswered(0, f"no answer from {url} "
                                f"({getattr(err, 'reason', err)})") from None
    raise AssertionError("unreachable")  # pragma: no cover


def _message(err: urllib.error.HTTPError) -> str:
    try:
        return str(json.loads(err.read())["error"])
    except Exception:  # noqa: BLE001 - a proxy's page: the status says enough
        return str(err.reason)
