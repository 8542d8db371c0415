"""``sa.Client``: ask a ``strongarm serve`` for plans, payloads and certificates.

Standard library only (``urllib``): a client machine needs no extra. Every answer is read
back with :func:`~strongarm.files.results.load_result`'s checks, so a plan is the same
:class:`~strongarm.files.results.SavedResult` a local ``strongarm solve --out`` file
gives::

    client = sa.Client("http://127.0.0.1:8321")
    result = client.plan(request, improve=False, seed=0)
    result.success, result.duration, result.q

Each call sends a fresh request id (or the one given), and a 503 (queue full) is retried
with the same id after the server's ``Retry-After``, so a retry never plans twice.
"""

from __future__ import annotations

import json
import time
import urllib.error
import urllib.request
import uuid

from ..errors import InputError
from ..files.inline import request_body

BAD_INPUT = (400, 409, 413, 422)


class ServiceError(RuntimeError):
    """The service could not answer: ``status`` 401, 500 (a worker died or failed),
    503 (busy or shutting down: ``retry_after`` s), 504 (the time limit passed), or 0
    (no connection)."""

    def __init__(self, status: int, message: str, retry_after: float | None = None):
        super().__init__(f"HTTP {status}: {message}" if status else message)
        self.status, self.message, self.retry_after = status, message, retry_after


class Client:
    """A client of ``strongarm serve``.

    Parameters
    ----------
    url : str
        The server, e.g. ``"http://127.0.0.1:8321"``.
    token : str, optional
        The bearer token (the server's ``--token-file``).
    retries : int
        Times a 503 is retried (after its ``Retry-After``), with the same request id.
    """

    def __init__(self, url: str = "http://127.0.0.1:8321", token: str | None = None,
                 retries: int = 2):
        self.url = url.rstrip("/")
        self.token = token
        self.retries = int(retries)

    def __repr__(self) -> str:
        return f"Client({self.url!r})"

    # ------------------------------------------------------------ HTTP
    def _call(self, method: str, route: str, body: dict | None = None,
              timeout: float | None = None) -> bytes:
        data = None if body is None else json.dumps(body, allow_nan=False).encode()
        headers = {"content-type": "application/json"}
        if self.token:
            headers["authorization"] = f"Bearer {self.token}"
        for attempt in range(self.retries + 1):
            req = urllib.request.Request(self.url + route, data=data, headers=headers,
                                         method=method)
            try:
                with urllib.request.urlopen(req, timeout=timeout) as r:
                    return r.read()
            except urllib.error.HTTPError as err:
                status, message, after = err.code, _message(err), err.headers.get(
                    "Retry-After")
                if status == 503 and attempt < self.retries:
                    time.sleep(min(float(after or 1), 30.0))
                    continue
                if status in BAD_INPUT:
                    raise InputError(message) from None
                raise ServiceError(status, message,
                                   None if after is None else float(after)) from None
            except (urllib.error.URLError, OSError) as err:
                reason = getattr(err, "reason", err)
                raise ServiceError(0, f"no answer from {self.url} ({reason})") from None
        raise AssertionError("unreachable")  # pragma: no cover

    def _post(self, route: str, request, options: dict, request_id: str | None,
              extra: dict | None = None) -> dict:
        opts = {k: v for k, v in options.items() if v is not None}
        body = {"request": request_body(request), "options": opts,
                "id": request_id or uuid.uuid4().hex, **(extra or {})}
        if not opts:
            body.pop("options")
        limit = opts.get("time_limit")
        text = self._call("POST", route, body, None if limit is None else limit + 30.0)
        return json.loads(text)

    # ------------------------------------------------------------ questions
    def plan(self, request, *, time_limit: float | None = None,
             improve: bool | str | None = None, seed: int | None = None,
             samples: int | None = None, starts: int | None = None,
             robustness: bool | None = None, request_id: str | None = None):
        """Plan ``request`` on the server (``POST /v1/plan``).

        Parameters
        ----------
        request : Request or dict
            What is asked (a URDF file's text is sent inline).
        time_limit : float, optional
            Seconds the request may take (the server stops it past that: 504).
        improve, seed, samples, starts : optional
            As for :func:`strongarm.solve` (``samples``: in the document).
        robustness : bool, optional
            False: skip the tracking check (``strongarm solve --no-robustness``).
        request_id : str, optional
            The id; a retry with it gets the same answer. Default: a fresh one.

        Returns
        -------
        SavedResult
            The document read back with :func:`~strongarm.files.results.load_result`'s
            checks (``data`` is the document; ``success`` only after the server's
            certificate).

        Raises
        ------
        InputError
            For a request the server refuses as bad input (the message names the field).
        ServiceError
            When the server cannot answer (busy, time limit, a worker died, no server).
        """
        doc = self._post("/v1/plan", request, {
            "time_limit": time_limit, "improve": improve, "seed": seed,
            "samples": samples, "starts": starts, "robustness": robustness}, request_id)
        return _result(doc, self.url)

    def payload(self, request, *, time_limit: float | None = None, seed: int | None = None,
                samples: int | None = None, starts: int | None = None,
                request_id: str | None = None) -> dict:
        """The largest verified payload (``POST /v1/payload``), as
        :func:`strongarm.max_payload` answers it.

        Parameters
        ----------
        request : Request or dict
            The arm, task, limits and scene (the mass goes at the robot's payload frame).
        time_limit, seed, samples, starts : optional
            As for :func:`strongarm.max_payload` (``samples``: in the document).
        request_id : str, optional
            The id; a retry with it gets the same answer. Default: a fresh one.

        Returns
        -------
        dict
            Its document (``strongarm.questions.payload/1``), checked like a result file.
        """
        from ..files.results import check_document

        doc = self._post("/v1/payload", request, {
            "time_limit": time_limit, "seed": seed, "samples": samples, "starts": starts},
            request_id)
        check_document(doc, f"the answer of {self.url}", need_samples=False)
        return doc

    def verify(self, document, request, request_id: str | None = None) -> dict:
        """The server's certificate of a trajectory (``POST /v1/verify``).

        Parameters
        ----------
        document : TrajectoryResult, SavedResult or dict
            The plan (its document is sent).
        request : Request or dict
            What it must do: robot, task, limits, scene.
        request_id : str, optional
            The id; a retry with it gets the same answer. Default: a fresh one.

        Returns
        -------
        dict
            A :class:`~strongarm.certify.verification.VerificationReport`'s JSON form
            (``passed`` is the verdict).
        """
        from ..files.results import as_document

        doc = as_document(document, "document")
        return self._post("/v1/verify", request, {}, request_id, {"document": doc})

    def health(self) -> dict:
        """``GET /v1/health``: the pool's state."""
        return json.loads(self._call("GET", "/v1/health", timeout=10.0))


def _message(err: urllib.error.HTTPError) -> str:
    try:
        return str(json.loads(err.read())["error"])
    except Exception:  # noqa: BLE001 - a proxy's page, say: its status says enough
        return err.reason or "error"


def _result(doc: dict, url: str):
    from ..files.results import result_of_document

    return result_of_document(doc, f"the answer of {url}")
