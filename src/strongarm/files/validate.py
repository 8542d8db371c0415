"""The validation pass every reader starts with: bounded files, YAML without aliases, every
number a finite float, one line per error naming the file, the entry and the quantity.

The readers (spec TOML, :mod:`strongarm.files.spec`; MoveIt YAML,
:mod:`strongarm.files.moveit`; saved results, :mod:`strongarm.files.results`) call, in
this order:

1. :func:`read_text` (or :func:`load_yaml`): the file exists, is at most
   :data:`~strongarm.defaults.MAX_INPUT_BYTES` long and is text; a YAML file holds no
   alias (``*name``: a file of a kilobyte could stand for gigabytes), at most
   :data:`~strongarm.defaults.MAX_DOCUMENT_NODES` values nested at most
   :data:`~strongarm.defaults.MAX_DOCUMENT_DEPTH` deep -- all checked on the parser's
   events, before any object is built; a malformed file is one line with its line and
   column.
2. :func:`check_numbers` on the parsed document: every number representable as a float
   (``10**400`` is an integer Python keeps but no float holds), and finite where the
   reader asks; the sizes again (a mapping handed in from Python has no file).
3. The reader's own checks, field by field, with :func:`number` for each number it uses.

Messages print a value with :func:`brief`, never a whole object.
"""

from __future__ import annotations

import math
import reprlib
import sys
from collections.abc import Callable, Mapping
from pathlib import Path

import numpy as np

from .. import defaults
from ..errors import InputError

__all__ = ["brief", "check_keys", "check_numbers", "json_entry", "load_yaml", "number", "read_text",
           "toml_entry", "yaml_entry"]

_REPR = reprlib.Repr()
_REPR.maxstring = _REPR.maxother = 60
_REPR.maxlist = _REPR.maxdict = _REPR.maxtuple = 6
_REPR.maxlevel = 3
FLOAT_MAX = sys.float_info.max


def brief(v) -> str:
    """A value for a message: short (at most a few dozen characters per item, a few
    items, three levels), whatever its size; a huge integer by its number of digits.

    Parameters
    ----------
    v : object

    Returns
    -------
    str
    """
    if isinstance(v, int) and not isinstance(v, bool) and abs(v) > FLOAT_MAX:
        return f"an integer of {_digits(v)} digits"
    return _REPR.repr(v)


def _digits(v: int) -> int:
    # str() of an int beyond sys.get_int_max_str_digits() raises: count by logarithm
    return int(math.log10(abs(v))) + 1


# ---------------------------------------------------------------------- files
def read_text(path, label: str, kind: str = "file",
              max_bytes: int = defaults.MAX_INPUT_BYTES) -> str:
    """The text of ``path``, refused if missing, too large or not UTF-8 text.

    Parameters
    ----------
    path : str or Path
    label : str
        Names the file in messages (usually the path as given).
    kind : str
        What the file should be ("spec file", "PlanningScene file"), for messages.
    max_bytes : int
        Largest size accepted (bytes).

    Returns
    -------
    str

    Raises
    ------
    InputError
        Naming the file and what is wrong.
    """
    p = Path(path)
    if not p.exists():
        raise InputError(f"{kind} {label!r} does not exist")
    if not p.is_file():
        raise InputError(f"{kind} {label!r} is not a file")
    size = p.stat().st_size
    if size > max_bytes:
        raise InputError(f"{label}: {size / 1e6:.1f} MB is more than the {max_bytes / 1e6:g} MB "
                         f"a {kind} may have (strongarm.defaults)")
    try:
        return p.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as err:
        raise InputError(f"{label}: cannot be read as UTF-8 text ({type(err).__name__})") \
            from None


def load_yaml(path, label: str, kind: str = "YAML file",
              items: tuple[tuple[str, ...], int, str] | None = None):
    """The document of a YAML file, checked on the parser's events before it is built:
    no alias, at most ``MAX_DOCUMENT_NODES`` values, at most ``MAX_DOCUMENT_DEPTH``
    deep (see the module docstring).

    Parameters
    ----------
    path : str or Path
    label : str
        Names the file in messages.
    kind : str
        What the file should be, for messages.
    items : (keys, int, str), optional
        The list at that path of mapping keys may have at most that many items (the
        third part names them in the message): counted on the events too, since building
        a document of 20 MB takes PyYAML seconds.

    Returns
    -------
    object
        What ``yaml.safe_load`` gives.

    Raises
    ------
    InputError
        One line: the file, the line and column where known, and what is wrong.
    """
    import yaml

    text = read_text(path, label, kind)
    loader = getattr(yaml, "CSafeLoader", yaml.SafeLoader)  # libyaml: ten times faster
    nodes = 0
    # per open mapping or list: [is a mapping, a key comes next, the last key, its path,
    # items so far]
    open_: list[list] = []
    node = (yaml.MappingStartEvent, yaml.SequenceStartEvent, yaml.ScalarEvent)
    try:
        for event in yaml.parse(text, Loader=loader):
            if isinstance(event, yaml.AliasEvent):
                raise InputError(f"{label}: YAML alias *{event.anchor}{_at(event.start_mark)} "
                                 "repeats an anchored value: aliases are refused (a file of a "
                                 "kilobyte can expand to gigabytes); write the values out")
            if isinstance(event, yaml.MappingEndEvent | yaml.SequenceEndEvent):
                open_.pop()
                continue
            if not isinstance(event, node):
                continue
            nodes += 1
            if nodes > defaults.MAX_DOCUMENT_NODES:
                raise InputError(f"{label}: more than {defaults.MAX_DOCUMENT_NODES:,} "
                                 f"values ({_at(event.start_mark).strip()}); a {kind} is far "
                                 "smaller (strongarm.defaults.MAX_DOCUMENT_NODES)")
            where = ()
            if open_:
                top = open_[-1]
                if top[0] and top[1]:  # a key
                    top[1], top[2] = False, getattr(event, "value", None)
                elif top[0]:  # a value
                    top[1], where = True, (*top[3], top[2])
                else:  # an item
                    top[4] += 1
                    where = (*top[3], None)
                    if items is not None and top[3] == items[0] and top[4] > items[1]:
                        raise InputError(f"{label}: {' '.join(items[0])}: more than "
                                         f"{items[1]:,} {items[2]}{_at(event.start_mark)} "
                                         "(strongarm.defaults)")
            if not isinstance(event, yaml.ScalarEvent):
                if len(open_) >= defaults.MAX_DOCUMENT_DEPTH:
                    raise InputError(f"{label}: lists and mappings nested more than "
                                     f"{defaults.MAX_DOCUMENT_DEPTH} deep"
                                     f"{_at(event.start_mark)}")
                open_.append([isinstance(event, yaml.MappingStartEvent), True, None, where,
                              0])
        return yaml.load(text, Loader=loader)  # noqa: S506 - a safe loader
    except InputError:
        raise
    except yaml.YAMLError as err:
        raise InputError(f"{label}: {_yaml_error(err)}") from None
    except (ValueError, OverflowError, RecursionError) as err:  # a 5000-digit integer, a
        raise InputError(f"{label}: not valid YAML: {_first_line(err)}") from None  # date


def _at(mark) -> str:
    return "" if mark is None else f" at line {mark.line + 1}, column {mark.column + 1}"


def _yaml_error(err) -> str:
    """PyYAML's several-line message as one line: what, where, in what."""
    problem = getattr(err, "problem", None)
    if problem is None:
        return f"not valid YAML: {_first_line(err)}"
    mark = getattr(err, "problem_mark", None) or getattr(err, "context_mark", None)
    context = getattr(err, "context", None)
    return (f"not valid YAML{_at(mark)}: {problem}" + (f" ({context})" if context else ""))


def _first_line(err: BaseException) -> str:
    text = str(err).strip()
    return text.splitlines()[0][:200] if text else type(err).__name__


# ---------------------------------------------------------------------- numbers
def number(v, label: str, *, strings: bool = False, bound: float | None = None,
           unit: str = "") -> float:
    """One number as a finite float: no bool, no integer beyond a float's range, no NaN
    or infinity, and ``|v| <= bound`` when a bound is given.

    Parameters
    ----------
    v : object
    label : str
        Names the quantity (with its file and entry) in the message.
    strings : bool
        Accept a string that spells a number (PyYAML reads ``1e-05`` as a string).
    bound : float, optional
        Largest magnitude accepted, in ``unit``.
    unit : str
        The quantity's unit, for messages.

    Returns
    -------
    float

    Raises
    ------
    InputError
    """
    kinds = (int, float, str) if strings else (int, float)
    if isinstance(v, bool) or not isinstance(v, kinds):
        raise InputError(f"{label} must be a number{' (' + unit + ')' if unit else ''}, got "
                         f"{brief(v)}")
    try:
        x = float(v)
    except ValueError:
        raise InputError(f"{label} must be a number, got {brief(v)}") from None
    except OverflowError:
        raise InputError(f"{label}: {brief(v)} is too large for a float (at most "
                         f"{FLOAT_MAX:.3g})") from None
    if not math.isfinite(x):
        raise InputError(f"{label} must be finite, got {brief(v)}")
    if bound is not None and abs(x) > bound:
        raise InputError(f"{label} = {x:.6g}{' ' + unit if unit else ''} is beyond the "
                         f"{bound:g}{' ' + unit if unit else ''} any input may have "
                         "(strongarm.defaults)")
    return x


def toml_entry(path: tuple) -> str:
    """A spec entry as its section and key: ``[task] start_pose.position[0]``.

    Parameters
    ----------
    path : tuple
        Keys and ``"[i]"`` tokens from the document's top.

    Returns
    -------
    str
    """
    if not path:
        return "the file"
    head, rest = path[0], path[1:]
    return f"[{head}]" + (" " + _dotted(rest) if rest else "")


def yaml_entry(path: tuple) -> str:
    """A MoveIt entry as the reader names it: ``world collision_objects[3] 'side_front'
    primitives[0] dimensions[1]`` (a list item by its ``id`` or ``joint_name``).

    Parameters
    ----------
    path : tuple
        Keys and ``"[i]"`` tokens from the document's top.

    Returns
    -------
    str
    """
    out = ""
    for k in path:
        out += k if _is_index(k) else (f" {k}" if out else str(k))
    return out or "the document"


def json_entry(path: tuple) -> str:
    """A result's entry as its field: ``field 'robot': gravity_m_s2[1]``.

    Parameters
    ----------
    path : tuple
        Keys and ``"[i]"`` tokens from the document's top.

    Returns
    -------
    str
    """
    if not path:
        return "the document"
    rest = _dotted(path[1:])
    return f"field {path[0]!r}" + (f": {rest}" if rest else "")


def _dotted(path: tuple) -> str:
    out = ""
    for k in path:
        out += k if _is_index(k) else (f".{k}" if out else str(k))
    return out


def _is_index(k) -> bool:
    return isinstance(k, str) and k.startswith("[")


def check_numbers(doc, where: str, entry: Callable[[tuple], str] = json_entry, *,
                  finite: bool = True, max_nodes: int | None = defaults.MAX_DOCUMENT_NODES,
                  max_depth: int = defaults.MAX_DOCUMENT_DEPTH,
                  index_after: bool = False) -> None:
    """Walk a parsed document: every number representable as a float (and finite with
    ``finite``), at most ``max_nodes`` values nested at most ``max_depth`` deep.

    Parameters
    ----------
    doc : object
        Mappings, lists and tuples of numbers, strings, booleans and None.
    where : str
        Names the document (its file) at the start of every message.
    entry : callable
        Turns a path of keys and ``"[i]"`` tokens into the entry's name
        (:func:`toml_entry`, :func:`yaml_entry`, :func:`json_entry`).
    finite : bool
        Refuse NaN and infinities too (else only what no float can hold).
    max_nodes : int or None
        Values visited at most (a value reached twice counts twice: a mapping built with
        shared parts cannot expand unseen); None: no bound.
    max_depth : int
        Nesting of lists and mappings at most.
    index_after : bool
        Name a vector's item after the quantity: ``[task] end_position must be finite,
        got nan at [1]`` (as the spec's own messages name the key).

    Raises
    ------
    InputError
        ``"{where}: {entry} must be finite, got nan"`` and the like.
    """
    def fail(node, problem: str, value=None, named: bool = True) -> InputError:
        path = _path(node)
        if not named:
            return InputError(f"{where}: {entry(path)} {problem}")
        name, at = _split(path, entry, index_after)
        return InputError(f"{where}: {name} {problem.format(v=brief(value), at=at)}")

    def scalar(e, node) -> bool:
        """Check a scalar in place (True), or say it is a container to visit (False)."""
        t = type(e)
        if t is float or isinstance(e, float):
            if finite and not math.isfinite(e):
                raise fail(node, "must be finite, got {v}{at}", e)
            return True
        if t is int or (isinstance(e, int) and not isinstance(e, bool)):
            if abs(e) > FLOAT_MAX:
                raise fail(node, f"is {{v}}{{at}}, too large for a float (at most "
                                 f"{FLOAT_MAX:.3g})", e)
            return True
        if isinstance(e, Mapping | list | tuple):
            return False
        if isinstance(e, np.ndarray | np.generic):  # a mapping handed in from Python
            a = np.asarray(e)
            if finite and a.dtype.kind in "fc" and not np.all(np.isfinite(a)):
                raise fail(node, "must be finite, got {v}{at}", e)
        return True  # str, bytes, bool, None, dates: no number

    if scalar(doc, None):
        return
    count = 1
    stack = [(doc, None, 0)]  # a node: (parent node, key, value, key is a list index)
    while stack:  # depth first, without recursion; scalars checked where they stand
        v, node, depth = stack.pop()
        if depth >= max_depth:
            raise fail(node, f"nests lists and mappings more than {max_depth} deep",
                       named=False)
        index = not isinstance(v, Mapping)
        children = []
        for k, e in (enumerate(v) if index else v.items()):
            child = (node, k, e, index)
            if not scalar(e, child):
                children.append((e, child, depth + 1))
        count += len(v)
        if max_nodes is not None and count > max_nodes:
            raise InputError(f"{where}: more than {max_nodes:,} values (lists, mappings, "
                             "numbers and strings together); refused as too large "
                             "(strongarm.defaults.MAX_DOCUMENT_NODES)")
        stack.extend(reversed(children))


def _path(node) -> tuple:
    """The keys and ``"[i]"`` tokens (a list item with its own name) from the top."""
    out = []
    while node is not None:
        node, key, value, index = node
        out.append(_index(key, value) if index else key)
    return tuple(reversed(out))


def _split(path: tuple, entry: Callable[[tuple], str], index_after: bool) -> tuple[str, str]:
    """The entry's name and, with ``index_after``, its trailing indices (`` at [1]``)."""
    if not index_after:
        return entry(path), ""
    k = len(path)
    while k > 1 and _is_index(path[k - 1]):
        k -= 1
    return entry(path[:k]), (" at " + "".join(path[k:]) if k < len(path) else "")


def _index(k: int, item) -> str:
    """A list index, with the item's own name when it has one (``[3] 'side_front'``)."""
    if isinstance(item, Mapping):
        for key in ("id", "joint_name", "name"):
            name = item.get(key)
            if isinstance(name, str) and name:
                return f"[{k}] {brief(name)}" if key == "id" else f"[{k}] ({name[:60]})"
    return f"[{k}]"


def check_keys(section: dict, allowed: set[str], where: str) -> None:
    """Raise ``ValueError`` naming ``where`` for keys of ``section`` not in ``allowed``."""
    unknown = set(section) - allowed
    if unknown:
        raise ValueError(f"{where}: unknown key(s) {brief(sorted(map(str, unknown)))}; allowed: "
                         f"{sorted(allowed)}")
