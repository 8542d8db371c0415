"""CasADi functions compiled to machine code, cached on disk.

strongarm's NLP functions are small CasADi SX functions of one sample point, mapped over
a hundred or so points. CasADi's virtual machine runs them at about 3 ns per instruction;
the same functions written out as C by CasADi's code generator and compiled by the
system C compiler run 2-10x faster (``benchmarks/bench_kernels.py``). One problem's
functions compile in about 0.3-1 s for the planar RR arm (1.5 s for a UR5); the shared
library is cached under :func:`cache_dir`, named by a hash of its C source, so an
identical problem later (another process, another run) only loads it. The task's
boundary values are inputs of the point functions, not constants in their code: the
problems of one robot, limits and spline counts share a library whatever their task.

Environment:

* ``STRONGARM_COMPILE=0`` turns compilation off (the VM is used: same results, slower);
* ``STRONGARM_CACHE`` moves the cache (default ``~/.cache/strongarm``; the libraries go
  to its ``kernels`` folder);
* ``CC`` names the C compiler (default: ``cc``, then ``gcc``).

Any failure to compile or load falls back to the VM with a warning: compilation only
ever changes speed. The cache keeps the ``MAX_LIBRARIES`` most recently used libraries.

Writing the C source only to hash it costs more than building the functions (0.8 s of
a 7-joint arm's 1.2 s). :func:`compile_keyed` skips both for functions the caller names
by an exact ``key`` (a hash of what determines them, e.g. the serialized point function
they are derived from): the functions of a key are kept in this process
(``MEMO_SIZE`` keys), and a small ``.key`` file beside the library says which library a
key's source compiled to, so another process finds it without the source. A library
found by key, or kept, is checked (names, shapes, the caller's numeric check) before use.
"""

from __future__ import annotations

import hashlib
import math
import os
import re
import shlex
import shutil
import signal
import subprocess
import tempfile
import threading
import warnings
from collections import OrderedDict
from collections.abc import Callable
from pathlib import Path

import casadi as ca

from .. import _deadline

_FLAGS = ("-shared", "-fPIC")
# gcc's -O1 makes these functions about 2x faster than -O0 but takes 4-5x longer to
# compile; above this many lines of C (a 6-joint arm's Hessian, say) -O0 is used.
_O1_MAX_LINES = 20_000
MAX_LIBRARIES = 300  # the cache keeps the most recently used (about 0.1-1 MB each)
MEMO_SIZE = 8  # keys whose functions this process keeps (a 7-joint arm's VM ones: 40 MB)
_MEMO: OrderedDict[tuple, tuple[dict[str, ca.Function], bool]] = OrderedDict()
_MEMO_LOCK = threading.Lock()


def cache_dir() -> Path:
    """Directory of the compiled libraries: ``$STRONGARM_CACHE/kernels`` (default
    ``~/.cache/strongarm/kernels``)."""
    root = Path(os.environ.get("STRONGARM_CACHE", Path.home() / ".cache" / "strongarm"))
    return root / "kernels"


def compiler() -> list[str] | None:
    """The C compiler command, or None when compilation is off or no compiler is found
    (a ``$CC`` that is not found is warned about)."""
    if os.environ.get("STRONGARM_COMPILE", "1").strip().lower() in ("0", "false", "no", "off"):
        return None
    cc = os.environ.get("CC", "").strip()
    if cc:
        words = shlex.split(cc)  # e.g. "ccache gcc"
        found = shutil.which(words[0])
        if found is None:
            warnings.warn(f"strongarm: CC={cc!r} is not found; using CasADi's VM (slower, "
                          "same results)", RuntimeWarning, stacklevel=3)
            return None
        return [found, *words[1:]]
    found = shutil.which("cc") or shutil.which("gcc")
    return [found] if found else None


def compile_functions(functions: list[ca.Function], label: str = "kernel",
                      key: str | None = None) -> tuple[dict[str, ca.Function], bool]:
    """Compiled versions of ``functions`` (by name), and whether they were compiled.

    Falls back to the functions themselves, expanded to SX, when there is no compiler
    or compiling fails (with a warning). A cached library that fails to load is
    rebuilt once. ``key``: an exact name of ``functions`` (see :func:`compile_keyed`),
    recorded beside their library.
    """
    names = [f.name() for f in functions]
    if len(set(names)) != len(names):
        raise ValueError(f"function names must be unique, got {names}")
    cc = compiler()
    if cc is not None:
        source = _source(functions, label)
        if key is not None:
            _record(key, label, cc, _library_path(source, label, cc), names)
        if math.isfinite(_deadline.remaining()) and not _library_path(source, label,
                                                                      cc).exists():
            # a request with a time limit does not wait for the compiler (a 7-joint arm's
            # kernels take 10-30 s): the VM now, the library built meanwhile for the next
            threading.Thread(target=_build_quietly, args=(source, label, cc),
                             daemon=True).start()
            return vm_functions(functions), False
        try:
            for attempt in range(2):
                path = _library_from_source(source, label, cc)
                try:
                    return {n: ca.external(n, str(path)) for n in names}, True
                except RuntimeError:
                    if attempt:
                        raise
                    path.unlink(missing_ok=True)  # damaged file: build it again
        except (OSError, RuntimeError, subprocess.SubprocessError) as err:
            first = str(err).splitlines()[0] if str(err) else repr(err)
            warnings.warn(f"strongarm: compiling {label} failed, using CasADi's VM "
                          f"(slower, same results): {first}", RuntimeWarning, stacklevel=2)
    return vm_functions(functions), False


def compile_keyed(key: str | None, build: Callable[[], list[ca.Function]], label: str,
                  compile: bool = True,
                  check: Callable[[dict[str, ca.Function]], bool] | None = None
                  ) -> tuple[dict[str, ca.Function], bool]:
    """:func:`compile_functions` of ``build()`` (or, ``compile`` False, the VM's), reused
    by ``key``.

    ``key`` must name the functions exactly: equal keys, equal functions (None: no
    reuse, today's build). The functions of a key are kept in this process; a library
    compiled for it earlier (another process) is loaded without ``build`` when it has
    the recorded names. Either is used only if ``check`` (shapes, values at a point)
    accepts it; otherwise (with a warning) the functions are built again.
    """
    cc = compiler() if compile else None
    memo = (key, label, tuple(cc) if cc else None, str(cache_dir()))
    if key is not None:
        with _MEMO_LOCK:
            kept = _MEMO.get(memo)
            if kept is not None:
                _MEMO.move_to_end(memo)
        if kept is not None:
            if _accepts(check, kept[0]):  # a few ms: a second guard
                return dict(kept[0]), kept[1]
            warnings.warn(f"strongarm: the {label} functions kept for this key do not "
                          "match this problem; building them again", RuntimeWarning,
                          stacklevel=2)
            with _MEMO_LOCK:
                _MEMO.pop(memo, None)
        found = _by_key(key, label, cc, check) if cc is not None else None
        if found is not None:
            _remember(memo, found, True)
            return dict(found), True
    if cc is None:
        fns, ok = vm_functions(build()), False
    else:
        fns, ok = compile_functions(build(), label, key)
    if key is not None and ok == (cc is not None):  # not a fallback that may pass
        _remember(memo, fns, ok)
    return fns, ok


def _accepts(check: Callable[[dict[str, ca.Function]], bool] | None,
             fns: dict[str, ca.Function]) -> bool:
    """Whether ``check`` accepts ``fns``; a check that fails refuses them (rebuilt)."""
    try:
        return check is None or bool(check(fns))
    except Exception:  # noqa: BLE001 - refusing only costs the build
        return False


def _remember(memo: tuple, fns: dict[str, ca.Function], ok: bool) -> None:
    with _MEMO_LOCK:
        _MEMO[memo] = (dict(fns), ok)
        _MEMO.move_to_end(memo)
        while len(_MEMO) > MEMO_SIZE:
            _MEMO.popitem(last=False)


def _key_path(key: str, label: str, cc: list[str]) -> Path:
    """The file that names the library of ``key`` (for this compiler and CasADi)."""
    digest = hashlib.sha256("\0".join([key, label, *cc, ca.__version__]).encode())
    return cache_dir() / f"{label}_{digest.hexdigest()[:24]}.key"


def _record(key: str, label: str, cc: list[str], library: Path, names: list[str]) -> None:
    """Write which library (file name) and functions ``key`` compiles to; atomically, as
    the libraries are. Failing to write only costs a later process the source."""
    path = _key_path(key, label, cc)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        with tempfile.NamedTemporaryFile("w", dir=path.parent, delete=False,
                                         suffix=".tmp") as f:
            f.write("\n".join([library.name, *names]) + "\n")
        os.replace(f.name, path)
    except OSError:
        pass


def _by_key(key: str, label: str, cc: list[str],
            check: Callable[[dict[str, ca.Function]], bool] | None
            ) -> dict[str, ca.Function] | None:
    """The functions of the library recorded for ``key``, or None (no record, no
    library, a damaged record or library, or ``check`` refused them)."""
    record = _key_path(key, label, cc)
    try:
        lines = record.read_text().split()
    except (OSError, UnicodeDecodeError):
        return None
    if len(lines) < 2 or not re.fullmatch(rf"{re.escape(label)}_[0-9a-f]{{24}}\.so",
                                          lines[0]):
        return None
    library = record.parent / lines[0]
    if not library.exists():  # pruned, or still being built
        return None
    try:
        fns = {n: ca.external(n, str(library)) for n in lines[1:]}
    except RuntimeError:  # a damaged library, or not these functions
        fns = None
    if fns is None or not _accepts(check, fns):
        warnings.warn(f"strongarm: {library.name}, recorded for these functions, does not "
                      "load or does not match them; building them again", RuntimeWarning,
                      stacklevel=3)
        record.unlink(missing_ok=True)
        return None
    for used in (library, record):
        try:
            os.utime(used)  # last use, for pruning
        except OSError:
            pass  # a read-only cache still serves
    return fns


def vm_functions(functions: list[ca.Function]) -> dict[str, ca.Function]:
    """``functions`` by name as they run in CasADi's VM, as they are.

    Not expanded to SX: they are maps of SX point functions, which the VM runs point by
    point as fast; expanding copies each point's graph once per point (MotionBenchMaker
    table_pick 0012, 7 joints: 5.8 s to expand in every worker, 0.1 s not to, the same
    evaluation time, measured side by side).
    """
    return {f.name(): f for f in functions}


def compile_nlpsol(name: str, nlp: dict, options: dict, label: str
                   ) -> tuple[ca.Function | None, bool]:
    """An IPOPT ``nlpsol`` whose NLP functions run as compiled C, and whether it is.

    CasADi writes the NLP's functions (objective, constraints, their derivatives and the
    Lagrangian's Hessian) as C; the library is cached like the point kernels. Returns
    ``(None, False)`` when there is no compiler or the build fails (with a warning):
    the caller then builds the solver for CasADi's VM (same results, slower).
    """
    cc = compiler()
    if cc is None:
        return None, False
    try:
        vm = ca.nlpsol(name, "ipopt", nlp, options)
        with tempfile.TemporaryDirectory() as tmp:
            # CasADi writes the file into the working directory under a plain name
            here = os.getcwd()
            os.chdir(tmp)
            try:
                vm.generate_dependencies(f"{label}.c")
            finally:
                os.chdir(here)
            source = (Path(tmp) / f"{label}.c").read_text()
        for attempt in range(2):
            path = _library_from_source(source, label, cc, "-O1")
            try:
                return ca.nlpsol(name, "ipopt", str(path), options), True
            except RuntimeError:
                if attempt:
                    raise
                path.unlink(missing_ok=True)
    except (OSError, RuntimeError, subprocess.SubprocessError) as err:
        first = str(err).splitlines()[0] if str(err) else repr(err)
        warnings.warn(f"strongarm: compiling {label} failed, using CasADi's VM (slower, "
                      f"same results): {first}", RuntimeWarning, stacklevel=2)
    return None, False


def _source(functions: list[ca.Function], label: str) -> str:
    """The C source of ``functions`` (CasADi's code generator)."""
    gen = ca.CodeGenerator(f"{label}.c", {"with_header": False})
    for f in functions:
        gen.add(f)
    return gen.dump()


def _build_quietly(source: str, label: str, cc: list[str]) -> None:
    """Build the library of ``source`` for a later request; a failure only means the VM."""
    try:
        _library_from_source(source, label, cc)
    except Exception:  # noqa: BLE001 - compiling only ever changes speed
        pass


def _flags(source: str, optimisation: str | None) -> tuple[str, ...]:
    if optimisation is None:
        optimisation = "-O1" if source.count("\n") <= _O1_MAX_LINES else "-O0"
    return (*_FLAGS, optimisation)


def _library_path(source: str, label: str, cc: list[str],
                  optimisation: str | None = None) -> Path:
    """Where the library of ``source`` is cached (whether or not it is built)."""
    flags = _flags(source, optimisation)
    key = hashlib.sha256("\0".join([source, *cc, *flags, ca.__version__]).encode())
    return cache_dir() / f"{label}_{key.hexdigest()[:24]}.so"


def _library_from_source(source: str, label: str, cc: list[str],
                         optimisation: str | None = None) -> Path:
    """The cached shared library compiled from C ``source`` (built if missing)."""
    flags = _flags(source, optimisation)
    path = _library_path(source, label, cc, optimisation)
    folder = path.parent
    if path.exists():
        try:
            os.utime(path)  # last use, for pruning
        except OSError:
            pass  # a read-only cache still serves
        return path
    folder.mkdir(parents=True, exist_ok=True)
    # Compile in a private temporary directory, then rename into place: concurrent
    # processes building the same library never see a partial file.
    with tempfile.TemporaryDirectory(dir=folder) as tmp:
        c_file = Path(tmp) / f"{label}.c"
        c_file.write_text(source)
        out = Path(tmp) / path.name
        code, err = _compile([*cc, *flags, "-o", str(out), str(c_file)])
        if code != 0:
            raise RuntimeError(f"{' '.join(cc)} exited with {code}: {err.strip()[:500]}")
        os.chmod(out, 0o755)
        os.replace(out, path)
    _prune(folder, keep=path)
    return path


def _compile(command: list[str], timeout: float = 600.0) -> tuple[int, str]:
    """Run the C compiler; returns its exit code and stderr.

    The compiler runs in a process group of its own, killed whole when this process is
    interrupted (or the compiler times out): killing ``cc`` alone leaves its ``cc1``
    compiling on into a deleted directory.
    """
    proc = subprocess.Popen(command, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                            text=True, start_new_session=True)
    try:
        _, err = proc.communicate(timeout=timeout)
    except BaseException:
        try:
            os.killpg(proc.pid, signal.SIGKILL)
        except ProcessLookupError:
            pass
        proc.wait()
        raise
    return proc.returncode, err


def _prune(folder: Path, keep: Path) -> None:
    """Delete the least recently used libraries beyond ``MAX_LIBRARIES`` (a process that
    has one loaded keeps it: the mapping outlives the file)."""
    libs = []
    for p in folder.glob("*.so"):
        try:
            libs.append((p.stat().st_mtime, p))
        except OSError:  # removed meanwhile by another process
            pass
    libs.sort(reverse=True)
    for _, p in libs[MAX_LIBRARIES:]:
        if p != keep:
            p.unlink(missing_ok=True)
    records = []  # the key records (a few hundred bytes each) likewise
    for p in folder.glob("*.key"):
        try:
            records.append((p.stat().st_mtime, p))
        except OSError:
            pass
    records.sort(reverse=True)
    for _, p in records[2 * MAX_LIBRARIES:]:
        p.unlink(missing_ok=True)
