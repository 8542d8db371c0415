"""The HTTP routes (FastAPI on Starlette; served by uvicorn, :mod:`strongarm.serve.command`).

``POST /v1/plan``, ``POST /v1/payload``, ``POST /v1/verify``, ``GET /v1/health``,
``GET /v1/schema`` and ``GET /metrics``. Statuses: 200 an answer (a plan request's
document may say ``success: false``: a valid request without a verified plan, the
command line's exit 1); 400 a body that is not JSON or names a server file; 401 a
missing or wrong bearer token; 409 an id reused for another body; 413 a body too large;
422 bad input (the command line's exit-2 message, naming the field); 500 a worker that
died or failed (named); 503 the queue is full or the server drains (``Retry-After``);
504 the time limit passed (what was tried). Every error body is
``{"error": message, "status": code}``.
"""

from __future__ import annotations

import asyncio
import hmac
import json
import time
from contextlib import asynccontextmanager
from dataclasses import dataclass, field
from importlib import resources

from fastapi import FastAPI, Request
from fastapi.responses import JSONResponse, Response

from . import access
from .answers import Answers, fingerprint
from .metrics import CONTENT_TYPE_LATEST, Metrics
from .pool import Failed, Full, Pool, Refused, TimedOut, WorkerDied
from .worker import world_key

RETRY_AFTER_S = 1


@dataclass
class Settings:
    """How a server runs (``strongarm serve``'s options)."""

    workers: int = 2
    queue: int = 16
    worlds: int = 8  # per worker
    max_time: float = 60.0  # s: a request's time limit when it asks none, and the most
    grace: float = 1.0  # s past a time limit before the worker is stopped
    max_body: int = access.MAX_INPUT_BYTES
    token: str | None = None
    answers: int = 1024
    urdf_dir: str = ""
    warm: list[dict] = field(default_factory=list)  # plan bodies run on every worker first


def _error(status: int, message: str, headers: dict | None = None) -> JSONResponse:
    return JSONResponse({"error": message, "status": status}, status_code=status,
                        headers=headers)


class Service:
    """The state behind the routes: the pool, the answers by id, the metrics."""

    def __init__(self, settings: Settings):
        self.settings = settings
        self.pool: Pool | None = None
        self.metrics: Metrics | None = None
        self.answers = Answers(settings.answers)
        self.started = time.time()
        self.draining = False

    async def start(self) -> None:
        """Start the workers and warm the given worlds on every one."""
        s = self.settings
        self.pool = Pool(s.workers, s.queue, s.worlds, s.urdf_dir, s.max_time, s.grace)
        self.metrics = Metrics(self.pool)
        await self.pool.start()
        for body in s.warm:
            jobs = [self.pool.submit("warm", body, world_key(body["request"]), "warm", pin=i)
                    for i in range(self.pool.size)]
            for job in jobs:
                await job.future

    async def stop(self) -> None:
        """Drain (admitted requests finish within their limits) and stop the workers."""
        self.draining = True
        await self.pool.drain(self.settings.max_time + self.settings.grace)
        self.pool.close()

    def authorised(self, request: Request) -> bool:
        """Whether the request carries the bearer token (always, without one)."""
        if self.settings.token is None:
            return True
        given = request.headers.get("authorization", "")
        return hmac.compare_digest(given.encode(), f"Bearer {self.settings.token}".encode())

    async def body_of(self, request: Request) -> bytes:
        """The raw body, refused (413) past the size bound. What is past it is read and
        dropped up to :data:`DRAIN_BYTES` (a client still sending when the server closes
        would see a reset, not the 413), never kept."""
        limit = self.settings.max_body
        n = request.headers.get("content-length")
        if n is not None and n.isdigit() and int(n) > limit:
            await _drain(request, int(n))
            raise access.BadBody(413, f"body: {n} bytes, more than the {limit} accepted")
        chunks, size = [], 0
        async for chunk in request.stream():
            size += len(chunk)
            if size > limit:
                await _drain(request, size)
                raise access.BadBody(413, f"body: more than the {limit} bytes accepted")
            chunks.append(chunk)
        return b"".join(chunks)

    async def answer(self, route: str, request: Request) -> Response:
        """The response of a POST route, counted and timed."""
        t0 = time.monotonic()
        status, content, headers, job = await self._answer(route, request)
        self.metrics.requests.labels(route, str(status)).inc()
        self.metrics.seconds.labels(route).observe(time.monotonic() - t0)
        if status == 200:
            return Response(content, media_type="application/json",
                            headers=_timing(job, time.monotonic() - t0))
        return _error(status, content, headers)

    async def _answer(self, route: str, request: Request):
        if not self.authorised(request):
            return 401, UNAUTHORISED, {"WWW-Authenticate": "Bearer"}, None
        try:
            body = access.check(route, access.parse(await self.body_of(request),
                                                    self.settings.max_body),
                                self.settings.max_time)
        except access.BadBody as err:
            return err.status, str(err), None, None
        rid, print_ = body.get("id"), fingerprint(route, body)
        seen = self.answers.get(rid, print_) if rid is not None else None
        if seen is not None and seen[0] == "conflict":
            return 409, f"id: {rid!r} was already used for a different request", None, None
        if seen is not None and seen[0] == "done":
            self.metrics.replayed.inc()
            return seen[1], seen[2], None, None
        if seen is not None:  # the same request still running: wait for its answer
            job = seen[1]
        else:
            if self.draining:
                return 503, "the server is shutting down", {"Retry-After": "5"}, None
            try:
                where = body["moveit"] if "moveit" in body else body["request"]
                job = self.pool.submit(route, body, world_key(where), rid)
            except Full as err:
                return 503, str(err), {"Retry-After": str(RETRY_AFTER_S)}, None
            if rid is not None:
                self.answers.running(rid, print_, job)
        status, content = await self._wait(job, request)
        if seen is None:
            if rid is not None:
                self.answers.finish(rid, print_, status, content)
            if job.cache_hit is not None:
                self.metrics.cache.labels("hit" if job.cache_hit else "miss").inc()
        return status, content, None, job

    async def _wait(self, job, request: Request):
        """The job's (status, content); a client gone away cancels it."""
        while True:
            try:
                doc = await asyncio.wait_for(asyncio.shield(job.future), 0.25)
                return 200, json.dumps(doc, allow_nan=False).encode()
            except TimeoutError:
                if await request.is_disconnected():
                    self.pool.cancel(job)
                    return 499, f"request {job.label}: the client went away; cancelled"
            except asyncio.CancelledError:
                return 499, f"request {job.label}: cancelled"
            except Refused as err:
                return 422, str(err)
            except TimedOut as err:
                return 504, str(err)
            except (WorkerDied, Failed) as err:
                return 500, str(err)

    def health(self) -> dict:
        """Liveness and the pool's state."""
        return {"status": "draining" if self.draining else "ok",
                "uptime_s": time.time() - self.started, **self.pool.state()}


DRAIN_BYTES = 100_000_000  # read and dropped at most past a refused body's bound


async def _drain(request: Request, size: int) -> None:
    if size > DRAIN_BYTES:
        return  # the client gets a reset: better than reading without end
    try:
        async for _ in request.stream():
            pass
    except Exception:  # noqa: BLE001 - a client gone, or the stream already read: done
        pass


def _timing(job, total: float) -> dict:
    """A ``Server-Timing`` header: the wait for a worker, the worker's time, the total (ms)."""
    if job is None or job.started is None or job.compute_s is None:
        return {"Server-Timing": f"total;dur={total * 1e3:.1f}"}
    wait = job.started - job.admitted
    return {"Server-Timing": f"queue;dur={wait * 1e3:.1f}, worker;dur={job.compute_s * 1e3:.1f}"
                             f", total;dur={total * 1e3:.1f}"}


UNAUTHORISED = "authorization: a bearer token is required (Authorization: Bearer <token>)"


def create_app(settings: Settings) -> FastAPI:
    """The application: the routes over a :class:`Service` (``app.state.service``)."""
    service = Service(settings)

    @asynccontextmanager
    async def lifespan(app: FastAPI):
        await service.start()
        try:
            yield
        finally:
            await service.stop()

    app = FastAPI(title="strongarm", lifespan=lifespan, openapi_url=None, docs_url=None,
                  redoc_url=None)
    app.state.service = service

    @app.post("/v1/plan")
    async def plan(request: Request):
        """A plan: the result document (strongarm.trajectory/1)."""
        return await service.answer("plan", request)

    @app.post("/v1/payload")
    async def payload(request: Request):
        """The largest verified payload (strongarm.questions.payload/1)."""
        return await service.answer("payload", request)

    @app.post("/v1/verify")
    async def verify(request: Request):
        """The certificate of a document against a request."""
        return await service.answer("verify", request)

    @app.get("/v1/health")
    async def health():
        """Liveness and the pool's state (no token needed)."""
        return service.health()

    @app.get("/v1/schema")
    async def schema(request: Request):
        """The JSON Schema of a plan body."""
        if not service.authorised(request):
            return _error(401, UNAUTHORISED)
        text = resources.files(__package__).joinpath("plan.schema.json").read_text()
        return Response(text, media_type="application/schema+json")

    @app.get("/metrics")
    async def metrics(request: Request):
        """Prometheus text format."""
        if not service.authorised(request):
            return _error(401, UNAUTHORISED)
        return Response(service.metrics.text(), media_type=CONTENT_TYPE_LATEST)

    return app
