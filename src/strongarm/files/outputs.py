"""Output paths: one check before any work, and a write that fails anyway said as bad input.

Every command that writes checks its outputs with :func:`check_output` before it computes
anything (a missing or read-only directory, a wrong suffix, a directory where a file is
meant, a name the file system would not take), and writes inside :func:`writing`: what
the check cannot foresee (root on a read-only file system such as ``/sys``, a full disk,
a quota) then ends as an :class:`~strongarm.errors.InputError` naming the option and the
path (the command line's exit 2), not as an internal error. The writers themselves are
atomic (:mod:`strongarm.files.atomic`), so a failed write leaves no partial file.
"""

from __future__ import annotations

import contextlib
import os
from collections.abc import Iterator, Sequence

from ..errors import InputError

KINDS = ("file", "bag", "directory")


def check_name(path: str, label: str, extra: int = 0) -> None:
    """Refuse an output name the file system would not take (``InputError`` naming
    ``label``), before any work: a file name longer than the directory's ``NAME_MAX``
    (255 bytes on most), or a path longer than its ``PATH_MAX``.

    Parameters
    ----------
    path : str
        The output path.
    label : str
        Names the option in the message.
    extra : int
        Bytes the writer adds to the name (a bag's ``NAME.mcap`` inside ``NAME/``).
    """
    d = os.path.dirname(os.path.abspath(path))
    name = os.fsencode(os.path.basename(os.path.abspath(path)))
    try:
        name_max, path_max = os.pathconf(d, "PC_NAME_MAX"), os.pathconf(d, "PC_PATH_MAX")
    except (OSError, ValueError):  # no such directory (said by the caller), or unknown
        name_max, path_max = 255, 4096
    if len(name) + extra > name_max:
        raise InputError(f"{label}: the file name is {len(name)} bytes long"
                         + (f" (plus {extra} the writer adds)" if extra else "")
                         + f"; the file system takes at most {name_max}")
    if len(os.fsencode(os.path.abspath(path))) + extra >= path_max:
        raise InputError(f"{label}: the path is longer than the {path_max} bytes the file "
                         "system takes")


def check_output(path: str | None, label: str, suffixes: Sequence[str] = (), *,
                 kind: str = "file", required: bool = False, noun: str = "") -> None:
    """Refuse an output ``path`` that cannot be written, before any work (``InputError``
    naming ``label``).

    Parameters
    ----------
    path : str or None
        The output; None: none asked for (nothing to check, unless ``required``).
    label : str
        The option or parameter, named in every message (``"--out"``).
    suffixes : sequence of str
        Endings the name must have (any of them; empty: any name).
    kind : {"file", "bag", "directory"}
        ``"file"``: a file in an existing, writable directory, not a directory itself
        and, if it exists, writable. ``"bag"``: a new directory ``NAME`` holding
        ``NAME.mcap`` (it must not exist yet). ``"directory"``: a directory that exists or
        can be made in an existing parent.
    required : bool
        Refuse a missing (None or empty) path.
    noun : str
        What the file holds, for the message on its suffix ("a csv file name must ...").
    """
    if kind not in KINDS:
        raise ValueError(f"kind must be one of {KINDS}, got {kind!r}")
    if path is None and not required:
        return
    if not path:
        raise InputError(f"{label}: no output path given")
    path = str(path)
    d = os.path.dirname(os.path.abspath(path))
    if kind == "directory":
        if os.path.exists(path) and not os.path.isdir(path):
            raise InputError(f"{label}: {path!r} exists and is not a directory")
        if not os.path.isdir(d):
            raise InputError(f"{label}: parent directory {d!r} does not exist")
        check_name(path, label)
        return
    if not os.path.isdir(d):
        raise InputError(f"{label}: directory {d!r} does not exist")
    if kind == "file" and os.path.isdir(path):
        raise InputError(f"{label}: {path!r} is a directory; give a file name")
    if not os.access(d, os.W_OK | os.X_OK):
        raise InputError(f"{label}: directory {d!r} is not writable")
    check_name(path, label, len(".mcap") if kind == "bag" else 0)
    if kind == "bag":
        if os.path.exists(path):
            raise InputError(f"{label}: {path!r} already exists; a bag is written as a new "
                             "directory")
        return
    if os.path.exists(path) and not os.access(path, os.W_OK):
        raise InputError(f"{label}: file {path!r} exists and is not writable")
    if suffixes and not path.lower().endswith(tuple(suffixes)):
        raise InputError(f"{label}: {f'a {noun} ' if noun else ''}file name must end with "
                         f"{' or '.join(suffixes)}, got {path!r}")


def make_directory(path: str, label: str) -> None:
    """Create the output directory ``path`` (and no parent) if missing, before any work;
    the file system's refusal is an ``InputError`` naming ``label`` (see :func:`writing`)."""
    with writing(path, label):
        if not os.path.isdir(path):
            os.mkdir(path)


@contextlib.contextmanager
def writing(path: str, label: str) -> Iterator[None]:
    """Write ``path`` in this block: an ``OSError`` raised by the write (the file system
    refused it after :func:`check_output` passed) becomes an ``InputError`` naming
    ``label`` and ``path`` -- "--out: cannot write /sys/kernel/v.html: Permission denied".
    """
    try:
        yield
    except OSError as err:
        why = err.strerror or str(err) or type(err).__name__
        raise InputError(f"{label}: cannot write {path}: {why}") from None
