"""``strongarm serve``: the planning service, started as its own program.

The service (``strongarm.serve``) sits beside the command line and neither imports the
other (tests/test_layers.py): this command replaces the process with
``python -m strongarm.serve`` and its options, so signals (SIGTERM: drain and exit) go
straight to the server. ``strongarm serve --help`` lists them.
"""

from __future__ import annotations

import importlib.util
import os
import sys

from ._args import InputError

HELP = ("serve plans over HTTP/JSON (the serve extra: FastAPI + uvicorn); "
        "strongarm serve --help lists its options")


def register(sub) -> None:
    p = sub.add_parser("serve", help=HELP, description=HELP, add_help=False)
    p.set_defaults(func=lambda args: exec_serve([]))


def exec_serve(argv: list[str]) -> int:
    """Become ``python -m strongarm.serve ARGV`` (returns only if that cannot start)."""
    for module in ("fastapi", "uvicorn", "prometheus_client"):
        if importlib.util.find_spec(module) is None:
            raise InputError(f"strongarm serve needs {module!r}: install the service's extra "
                             "(pip install 'strongarm[serve]'; make setup does)")
    sys.stdout.flush()
    sys.stderr.flush()
    os.execv(sys.executable, [sys.executable, "-m", "strongarm.serve", *argv])
    return 0  # pragma: no cover - execv does not return
