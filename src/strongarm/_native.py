"""strongarm's compiled extension: batched geometry queries, built on first use and cached.

``native/geometry.cpp`` (package data) is a small Boost.Python module over Pinocchio and coal:
object placements, joint Jacobians, coal distances and collision tests for many postures and
object pairs in one call (:class:`strongarm.model.scene.batch.GeometryBatch` uses it). It is
compiled with the system C++ compiler against the headers and libraries that the installed
``pin``, ``coal``, ``eigenpy`` and ``cmeel-eigen`` wheels ship (about 20 s, once), into
``~/.cache/strongarm/native`` (``STRONGARM_NATIVE_CACHE`` moves it), named by a hash of the
source, the flags and the library versions; a second process waits on a lock file instead of
compiling it again. ``make setup`` builds it (``python -m strongarm._native``).

Environment: ``STRONGARM_NATIVE=0`` turns it off; ``CXX`` names the compiler (default ``c++``,
then ``g++``). When it cannot be built or loaded, :func:`geometry_module` returns None (with one
warning per process) and callers use the same queries written in Python, slower: the extension
only ever changes speed, never a result (a test compares the two). This module imports nothing
of strongarm.
"""

from __future__ import annotations

import fcntl
import hashlib
import importlib.machinery
import importlib.util
import os
import shlex
import shutil
import subprocess
import sys
import sysconfig
import tempfile
import warnings
from pathlib import Path

NAME = "strongarm_geometry"
SOURCE = Path(__file__).parent / "native" / "geometry.cpp"
# what Pinocchio's CMake config asks of its users (INTERFACE_COMPILE_DEFINITIONS)
DEFINES = ("BOOST_MPL_LIMIT_LIST_SIZE=30", "BOOST_MPL_LIMIT_VECTOR_SIZE=30",
           "BOOST_MPL_CFG_NO_PREPROCESSED_HEADERS", "BOOST_FUSION_INVOKE_MAX_ARITY=12",
           "PINOCCHIO_ENABLE_TEMPLATE_INSTANTIATION", "PINOCCHIO_WITH_COLLISION")
FLAGS = ("-O2", "-std=c++17", "-shared", "-fPIC", "-Wno-deprecated-declarations")
LIBRARIES = ("pinocchio_default", "pinocchio_collision", "coal", "eigenpy")
TIMEOUT = 600.0  # s for one compilation (about 20 s on a 2-core machine)

_state: dict = {"module": None, "tried": False}


def cache_dir() -> Path:
    """Folder of the built extension: ``$STRONGARM_NATIVE_CACHE``, default
    ``~/.cache/strongarm/native`` (not under ``$STRONGARM_CACHE``, which tests and
    benchmarks point at fresh folders: the build depends on nothing they change)."""
    default = Path.home() / ".cache" / "strongarm" / "native"
    return Path(os.environ.get("STRONGARM_NATIVE_CACHE", default))


def _enabled() -> bool:
    return os.environ.get("STRONGARM_NATIVE", "1").strip().lower() not in ("0", "false", "no",
                                                                             "off")


def _compiler() -> list[str] | None:
    cxx = os.environ.get("CXX", "").strip()
    if cxx:
        words = shlex.split(cxx)
        found = shutil.which(words[0])
        return [found, *words[1:]] if found else None
    found = shutil.which("c++") or shutil.which("g++")
    return [found] if found else None


def _prefix() -> Path:
    """The cmeel prefix that the ``pin`` wheel installed (headers in include/, libraries in
    lib/)."""
    import pinocchio

    return Path(pinocchio.__file__).resolve().parents[4]


def _versions() -> str:
    import coal
    import eigenpy
    import pinocchio

    return (f"{pinocchio.__version__}/{coal.__version__}/{eigenpy.__version__}/"
            f"{sys.version_info[:2]}/{sysconfig.get_platform()}")


def _command(out: Path) -> list[str]:
    import numpy

    prefix = _prefix()
    inc = prefix / "include"
    boost_python = f"boost_python{sys.version_info[0]}{sys.version_info[1]}"
    cmd = [*_compiler(), *FLAGS, str(SOURCE), "-o", str(out),
           f"-I{inc}", f"-I{inc / 'eigen3'}", f"-I{sysconfig.get_paths()['include']}",
           f"-I{numpy.get_include()}", *(f"-D{d}" for d in DEFINES),
           f"-L{prefix / 'lib'}", f"-Wl,-rpath,{prefix / 'lib'}",
           *(f"-l{lib}" for lib in (*LIBRARIES, boost_python))]
    return cmd


def library_path() -> Path:
    """Where the extension of this source and these library versions is (or will be)."""
    key = hashlib.sha1((SOURCE.read_text() + repr(FLAGS + DEFINES) + _versions()).encode())
    return cache_dir() / key.hexdigest()[:16] / f"{NAME}.so"


def build(quiet: bool = False) -> Path:
    """Compile the extension into the cache (if it is not there yet) and return its path.

    Raises
    ------
    RuntimeError
        When no C++ compiler is found or compilation fails (the message holds the
        compiler's last lines).
    """
    path = library_path()
    if path.is_file():
        return path
    if _compiler() is None:
        raise RuntimeError("no C++ compiler (set CXX, or install g++)")
    if not (_prefix() / "include" / "eigen3").is_dir():
        raise RuntimeError("Eigen's headers are missing (pip install cmeel-eigen)")
    path.parent.mkdir(parents=True, exist_ok=True)
    with open(path.parent / "lock", "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)  # another process may be compiling it
        if path.is_file():
            return path
        with tempfile.TemporaryDirectory(dir=path.parent) as tmp:
            out = Path(tmp) / path.name
            if not quiet:
                print(f"strongarm: compiling the geometry extension into {path.parent} "
                      "(once, about 20 s)", file=sys.stderr, flush=True)
            p = subprocess.run(_command(out), capture_output=True, text=True, timeout=TIMEOUT)
            if p.returncode != 0 or not out.is_file():
                tail = "\n".join((p.stderr or p.stdout).strip().splitlines()[-5:])
                raise RuntimeError(f"compiling {SOURCE.name} failed: {tail}")
            os.replace(out, path)
    return path


def geometry_module():
    """The compiled extension (built on first use), or None where it cannot be had."""
    if _state["tried"]:
        return _state["module"]
    _state["tried"] = True
    if not _enabled():
        return None
    try:
        import pinocchio  # noqa: F401 - registers the converters the extension uses

        path = build()
        loader = importlib.machinery.ExtensionFileLoader(NAME, str(path))
        spec = importlib.util.spec_from_file_location(NAME, str(path), loader=loader)
        module = importlib.util.module_from_spec(spec)
        loader.exec_module(module)
    except KeyboardInterrupt:
        _state["tried"] = False
        raise
    except Exception as err:  # noqa: BLE001 - any failure means "use the Python queries"
        warnings.warn(f"strongarm: the compiled geometry extension is not available ({err}); "
                      "using the same queries in Python (slower, same results)",
                      RuntimeWarning, stacklevel=2)
        return None
    _state["module"] = module
    return module


if __name__ == "__main__":  # make setup: build it once, ahead of the first request
    print(build())
