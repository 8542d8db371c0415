"""``strongarm serve``: start the planning service (uvicorn), its options and its exit.

Bound to 127.0.0.1 by default; a host beyond loopback needs ``--token-file`` (a bearer
token every route but ``/v1/health`` asks for). Prints one line when ready::

    strongarm serve: ready on http://127.0.0.1:8321 (2 workers, queue 16)

SIGTERM or Ctrl-C: no new request is admitted (503), the ones admitted finish within
their time limits, then the workers stop and the process exits 0. Exit codes: 0 after a
clean stop, 2 for bad options (the message names the option).
"""

from __future__ import annotations

import argparse
import ipaddress
import os
import shutil
import signal
import sys
import tempfile
from collections.abc import Sequence

from ..errors import InputError

DEFAULT_PORT = 8321


def build_parser() -> argparse.ArgumentParser:
    """The options of ``strongarm serve``."""
    from .pool import default_workers

    p = argparse.ArgumentParser(
        prog="strongarm serve",
        description="Serve plans over HTTP/JSON (FastAPI + uvicorn): POST /v1/plan, "
                    "/v1/payload, /v1/verify; GET /v1/health, /v1/schema, /metrics. "
                    "Times in s, sizes in bytes.")
    p.add_argument("--host", default="127.0.0.1",
                   help="address to bind (default 127.0.0.1); beyond loopback only with "
                        "--token-file")
    p.add_argument("--port", type=int, default=DEFAULT_PORT,
                   help=f"TCP port (default {DEFAULT_PORT}; 0: any free port, printed)")
    p.add_argument("--token-file", help="file holding the bearer token clients must send")
    p.add_argument("--workers", type=int, default=default_workers(),
                   help="worker processes (default: the cores, here %(default)s)")
    p.add_argument("--queue", type=int, default=16,
                   help="requests that may wait for a worker; past it 503 (default 16)")
    p.add_argument("--worlds", type=int, default=8,
                   help="worlds (robot + scene + kernels) each worker keeps (default 8)")
    p.add_argument("--max-time", type=float, default=60.0,
                   help="s: the time limit of a request that gives none, and the largest "
                        "accepted (default 60)")
    p.add_argument("--grace", type=float, default=1.0,
                   help="s past a request's time limit before its worker is stopped "
                        "(default 1)")
    p.add_argument("--max-body", type=int, default=None,
                   help="bytes of a request body at most (default 20000000)")
    p.add_argument("--warm", nargs="+", default=[], metavar="SPEC",
                   help="TOML specs whose worlds every worker builds (and plans once, "
                        "improve false, with the spec's [solve] starts and seed) before "
                        "the server says it is ready")
    return p


def _settings(args):
    from .access import MAX_INPUT_BYTES
    from .app import Settings

    for name, v, lo in (("--workers", args.workers, 1), ("--queue", args.queue, 0),
                        ("--worlds", args.worlds, 1), ("--port", args.port, 0)):
        if v < lo or (name == "--port" and v > 65535):
            raise InputError(f"{name} must be an integer >= {lo}, got {v}")
    if not 0 < args.max_time < 1e6 or not 0 <= args.grace < 1e6:
        raise InputError("--max-time must be > 0 s and --grace >= 0 s")
    token = None
    if args.token_file:
        try:
            token = open(args.token_file).read().strip()
        except OSError as err:
            raise InputError(f"--token-file {args.token_file!r} cannot be read ({err})"
                             ) from None
        if len(token) < 16:
            raise InputError(f"--token-file {args.token_file!r}: the token must be at least "
                             f"16 characters")
    if not _loopback(args.host) and token is None:
        raise InputError(f"--host {args.host}: serving beyond loopback needs --token-file "
                         "(a bearer token); the server refuses to start without one")
    return Settings(workers=args.workers, queue=args.queue, worlds=args.worlds,
                    max_time=args.max_time, grace=args.grace,
                    max_body=args.max_body or MAX_INPUT_BYTES, token=token,
                    urdf_dir=tempfile.mkdtemp(prefix="strongarm-serve-"),
                    warm=[_warm_body(s) for s in args.warm])


def _loopback(host: str) -> bool:
    if host == "localhost":
        return True
    try:
        return ipaddress.ip_address(host).is_loopback
    except ValueError:
        return False


def _warm_body(spec: str) -> dict:
    from ..files.inline import request_body
    from ..files.spec import load_spec

    spec = load_spec(spec)
    opts = {"improve": False}
    for key in ("starts", "seed"):  # the spec's [solve] choices that reach a plan's options
        if spec.solve.get(key) is not None:
            opts[key] = spec.solve[key]
    return {"request": request_body(spec.request()), "options": opts}


def run(settings, host: str, port: int) -> int:
    """Serve until SIGTERM/Ctrl-C; returns the exit code."""
    import uvicorn

    from .app import create_app

    class Server(uvicorn.Server):
        def handle_exit(self, sig, frame):
            app.state.service.draining = True  # admitted requests finish; new ones 503
            super().handle_exit(sig, frame)

        async def startup(self, sockets=None):
            await super().startup(sockets)
            if self.started:
                bound = self.servers[0].sockets[0].getsockname()[1] if self.servers else port
                print(f"strongarm serve: ready on http://{host}:{bound} ({settings.workers} "
                      f"workers, queue {settings.queue})", flush=True)

    app = create_app(settings)
    config = uvicorn.Config(app, host=host, port=port, log_level="warning", lifespan="on",
                            timeout_graceful_shutdown=int(settings.max_time
                                                          + settings.grace + 1),
                            access_log=False)
    # uvicorn raises a captured signal again once it has shut down, to the handler found
    # at start: a no-op one here, so a drained server exits 0 (not "killed by SIGTERM")
    previous = {s: signal.signal(s, _ignore) for s in (signal.SIGTERM, signal.SIGINT)}
    try:
        Server(config).run()
    finally:
        for s, handler in previous.items():
            signal.signal(s, handler)
        shutil.rmtree(settings.urdf_dir, ignore_errors=True)  # the URDF texts received
    return 0


def _ignore(signum, frame) -> None:
    """A signal already handled (uvicorn drained the server)."""


def main(argv: Sequence[str] | None = None) -> int:
    """``strongarm serve`` (``python -m strongarm.serve``); returns the exit code."""
    args = build_parser().parse_args(argv)
    try:
        settings = _settings(args)
    except (InputError, ValueError, FileNotFoundError) as err:
        print(f"strongarm serve: error: {err}", file=sys.stderr)
        return 2
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    return run(settings, args.host, args.port)
