"""The ``strongarm`` command line (argparse). All quantities SI: rad, rad/s, s, N*m, kg, m.

Every command validates its input before any work and writes its output files
atomically, so bad input exits non-zero and leaves no file behind. Exit codes:

* 0 -- success (a verified result);
* 1 -- a valid request without a verified result (the JSON, if asked for, says why);
* 2 -- bad input (the message names the quantity);
* 3 -- an internal error: one line on stderr, the traceback saved to a file it names;
* 130 -- interrupted (Ctrl-C); finished work is kept.

This package is the only code that knows the options' names; each sub-command lives in
its own module and registers itself here. It may import every other layer; none
imports it.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence

from ._args import EXIT_BAD_INPUT, EXIT_NOT_FOUND, InputError

EXIT_INTERNAL = 3
EXIT_INTERRUPTED = 130

__all__ = ["EXIT_BAD_INPUT", "EXIT_INTERNAL", "EXIT_INTERRUPTED", "EXIT_NOT_FOUND",
           "InputError", "build_parser", "main"]

EXIT_CODES = """exit codes: 0 success; 1 valid request, no verified result; 2 bad input;
3 internal error (traceback saved to a file); 130 interrupted"""


def build_parser() -> argparse.ArgumentParser:
    """The parser of every sub-command."""
    from . import analysis, baseline, batch, export, payload, serve, solve, track, view

    parser = argparse.ArgumentParser(
        prog="strongarm",
        description="Smooth trajectories that let a robot arm carry more than its rated "
                    "payload (Gallant & Gosselin 2016). SI units throughout.",
        epilog=EXIT_CODES)
    sub = parser.add_subparsers(dest="command", required=True)
    for module in (solve, baseline, payload, analysis, batch, view, export, track, serve):
        module.register(sub)
    return parser


def _save_traceback() -> str:
    """Write the current exception's traceback to a file; returns its path."""
    import os
    import tempfile
    import traceback

    fd, path = tempfile.mkstemp(prefix="strongarm-error-", suffix=".txt")
    with os.fdopen(fd, "w") as f:
        traceback.print_exc(file=f)
    return path


def _terminate(signum, frame):  # SIGTERM: unwind like Ctrl-C, removing partial files
    raise KeyboardInterrupt


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; returns the exit code (see the module docstring)."""
    import signal
    import threading

    previous = None
    if threading.current_thread() is threading.main_thread():
        previous = signal.signal(signal.SIGTERM, _terminate)
    try:
        return _main(argv)
    finally:
        if previous is not None:
            signal.signal(signal.SIGTERM, previous)


def _main(argv: Sequence[str] | None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    if argv[:1] == ["serve"]:  # the service's own program parses its options
        from .serve import exec_serve

        try:
            return exec_serve(argv[1:])
        except InputError as err:
            print(f"strongarm serve: error: {err}", file=sys.stderr)
            return EXIT_BAD_INPUT
    parser = build_parser()
    for token in argv:
        if token == "--":  # what follows is positional
            break
        # argparse reads "--option=--" as the option with no value at all ([]), which a
        # default could then hide: refuse it like any other missing value
        if token.startswith("--") and token.endswith("=--"):
            print(f"strongarm: error: argument {token[:-3]}: expected a value, got '--'",
                  file=sys.stderr)
            return EXIT_BAD_INPUT
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # --help (0) or a usage error (2): return, don't exit
        return int(exc.code or 0)
    from .._interrupt import watching

    try:
        with watching():  # an interrupt that C code turned into another error is one
            return int(args.func(args) or 0)
    except (InputError, ValueError, KeyError, FileNotFoundError) as err:
        msg = err.args[0] if isinstance(err, KeyError) and err.args else str(err)
        print(f"strongarm {args.command}: error: {msg}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:
        print("strongarm: interrupted; finished work was kept", file=sys.stderr)
        return EXIT_INTERRUPTED
    except Exception as err:  # noqa: BLE001 - a bug: say so in one line, keep the trace
        path = _save_traceback()
        print(f"strongarm {args.command}: internal error ({type(err).__name__}); the "
              f"traceback is in {path}", file=sys.stderr)
        return EXIT_INTERNAL


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
