"""Problem files (TOML or JSON, one tree) and the :class:`Problem` they describe.

Files are read exactly as written: a float literal such as ``0.1`` is kept as its text
(tomllib and json call a ``parse_float`` hook with it; :class:`~qigraph.rational.FloatText`)
and read as ``Fraction(1, 10)``, strings such as ``"1/3"`` are exact rationals, and
nothing passes through a binary float (:mod:`qigraph.rational` holds the number policy).
Integer fields (horizons, indices, delays, the 0/1 entries of binary matrices) take
integer literals only: ``horizon = 2.0`` and ``S = [[1.0]]`` are refused.  See ``docs/file-format.rst`` for the format.
"""

from __future__ import annotations

import json
import os
import re
import secrets
import sys
import tomllib
from pathlib import Path

from .errors import InvalidInputError, require_keys, require_table
from .limits import check_horizon, check_stacked, read_text
from .output import write_output
from .plant import Plant, as_plant, require_compatible
from .rational import FloatText, ParsedFloats, show
from .structure import InformationStructure

__all__ = ["Problem", "load", "loads", "load_sections", "dump", "dumps", "format_of",
           "toml_loads"]

class Problem:
    """A plant with an information structure, as in a problem file.

    Parameters
    ----------
    plant : Plant
    structure : InformationStructure
    control : qigraph.Control, optional
        The ``[control]`` section (Problem 2's data) for ``qigraph solve``; its sizes
        must match the plant.

    Examples
    --------
    >>> import qigraph as qg
    >>> prob = qg.Problem(qg.Plant([["1/2"]], [[1]]), qg.sensing([[1]], horizon=2))
    >>> prob.to_dict()["plant"]["A"], prob.to_dict()["structure"]
    ([['1/2']], {'type': 'sensing', 'horizon': 2, 'S': [[1]]})
    >>> loads(json.dumps(prob.to_dict()), format="json").plant == prob.plant
    True
    """

    def __init__(self, plant: Plant, structure: InformationStructure, *, control=None):
        plant = as_plant(plant)
        require_compatible(plant, structure)
        if control is not None:
            from .synthesis.control import Control

            if not isinstance(control, Control):
                raise InvalidInputError("control", expected="a qigraph.Control or None",
                                        found=type(control).__name__)
            try:
                control.require_compatible(plant)
            except InvalidInputError as exc:
                raise exc.within(prefix="control") from None
        self.plant = plant
        self.structure = structure
        self.control = control

    def to_dict(self) -> dict:
        """The problem file's tree, JSON-ready, with exact rationals as ints or strings."""
        plant = {key: self.plant.rational(key).rows() if not self.plant.listed(key) else
                 [M.rows() for M in self.plant.rational(key)] for key in "ABCDH"}
        tree = {"plant": plant, "structure": _structure_tree(self.structure)}
        if self.control is not None:
            tree["control"] = self.control.to_dict()
        return tree

    def __repr__(self) -> str:
        return f"Problem({self.plant!r}, {self.structure!r})"


def load(path: str | Path) -> Problem:
    """Read a problem file; ``.json`` is JSON, anything else TOML.

    Raises
    ------
    InvalidInputError
        Naming the file, the key, what was expected and what was found.
    """
    if not isinstance(path, str | os.PathLike):
        raise InvalidInputError("path", expected="a file path (str or os.PathLike)",
                                found=type(path).__name__)
    path = Path(path)
    text = read_text(path)
    fmt = "json" if path.suffix.lower() == ".json" else "toml"
    return loads(text, format=fmt, source=str(path))


def loads(text: str, *, format: str = "toml", source: str | None = None) -> Problem:
    """Parse a problem from text in ``format`` ``"toml"`` or ``"json"``.

    Examples
    --------
    >>> prob = loads('[plant]\\nA = [[0.1]]\\nB = [[1]]\\n[structure]\\ntype = "sensing"\\n'
    ...              'horizon = 2\\nS = [[1]]\\n')
    >>> prob.plant.A[0, 0]
    Fraction(1, 10)
    >>> loads('[plant]\\nA = [[1]]\\nB = [[1]]\\nE = 1\\n[structure]', source="bad.toml")
    Traceback (most recent call last):
        ...
    qigraph.errors.InvalidInputError: bad.toml: plant.E: expected one of the keys A, B, C, D, H, found unknown key 'E'
    """
    try:
        tree = _parse(text, format=format)
        return _problem(tree)
    except InvalidInputError as exc:
        raise exc.within(source=source) from None


def load_sections(path: str | Path, *, sections: tuple[str, ...]) -> tuple[Problem, dict]:
    """Read a problem file that may also hold the top-level tables ``sections`` (such as
    ``[sweep]`` for ``qigraph sweep``): the problem, and those tables as found (a
    section that is absent is not in the dict).  Every other key is read as by
    :func:`load`.

    Examples
    --------
    >>> problem, extra = load_sections("examples/sweeps/platoon.toml", sections=("sweep",))
    >>> problem.structure.kind, sorted(extra["sweep"])
    ('delays', ['cost', 'links', 'options'])
    """
    path = Path(path)
    text = read_text(path)
    try:
        tree = _parse(text, format="json" if path.suffix.lower() == ".json" else "toml")
        extra = {name: tree.pop(name) for name in sections if name in tree}
        return _problem(tree), extra
    except InvalidInputError as exc:
        raise exc.within(source=str(path)) from None


def dump(problem: Problem, path: str | Path) -> None:
    """Write ``problem`` to ``path``: JSON for ``.json``, TOML for ``.toml``; atomically,
    never over an existing file's contents half-written (:func:`qigraph.output.write_output`).

    Raises
    ------
    InvalidInputError
        For another extension, or a path that cannot be written.
    """
    if not isinstance(problem, Problem):
        raise InvalidInputError("problem", expected="a qigraph.Problem",
                                found=type(problem).__name__)
    if not isinstance(path, str | os.PathLike):
        raise InvalidInputError("path", expected="a file path (str or os.PathLike)",
                                found=type(path).__name__)
    write_output(path, dumps(problem, format=format_of(path, key="path")), option="path")


def dumps(problem: Problem, *, format: str = "toml") -> str:
    """The text of ``problem`` as a problem file, ``format`` ``"toml"`` or ``"json"``.

    Examples
    --------
    >>> import qigraph as qg
    >>> print(dumps(qg.Problem(qg.Plant([[0]], [[1]]), qg.sensing([[1]], horizon=2))))
    [plant]
    A = [[0]]
    B = [[1]]
    C = [[1]]
    D = [[1]]
    H = [[0]]
    <BLANKLINE>
    [structure]
    type = "sensing"
    horizon = 2
    S = [[1]]
    <BLANKLINE>
    """
    if not isinstance(problem, Problem):
        raise InvalidInputError("problem", expected="a qigraph.Problem",
                                found=type(problem).__name__)
    tree = problem.to_dict()
    if format == "json":
        return json.dumps(tree, indent=1) + "\n"
    if format == "toml":
        return _toml(tree)
    raise InvalidInputError("format", expected="toml or json", found=show(format))


def format_of(path: str | Path, *, key: str = "--out") -> str:
    """``"json"`` or ``"toml"``, by the extension of ``path`` (``-`` is TOML).

    Examples
    --------
    >>> format_of("x.yaml")
    Traceback (most recent call last):
        ...
    qigraph.errors.InvalidInputError: x.yaml: --out: expected a .toml or .json file, found extension '.yaml'
    """
    if str(path) == "-":
        return "toml"
    suffix = Path(path).suffix.lower()
    if suffix not in (".toml", ".json"):
        raise InvalidInputError(key, expected="a .toml or .json file",
                                found=f"extension {suffix!r}" if suffix else "no extension",
                                source=str(path))
    return suffix[1:]


# -- parsing -----------------------------------------------------------------------------

def _unique_keys(pairs: list, repeated: list) -> dict:
    """A JSON object, refusing a repeated key (which would hide one of its values): the
    key is marked and noted in ``repeated``, and :func:`_parse` names it with its full
    path."""
    out = {}
    for key, value in pairs:
        if key in out:
            out[key] = _Repeated(key)
            repeated.append(key)
            continue
        out[key] = value
    return out


class _Repeated:
    """The value of a key given twice in one JSON object."""

    __slots__ = ("key",)

    def __init__(self, key: str):
        self.key = key


_TAG = "\x00"
"""What the JSON reader puts in front of the text of each float literal."""

_NUL_ESCAPE = re.compile(r"\\u0000", re.IGNORECASE)


def _untag(value, path: str):
    """The JSON tree with each tagged float literal a :class:`FloatText`, and each of the
    plant's matrices (:data:`_REAL_MATRICES`) whose strings are all float literals a
    :class:`~qigraph.rational.ParsedFloats` of their plain texts."""
    if isinstance(value, dict):
        return {key: _untag(item, f"{path}.{key}" if path else key)
                for key, item in value.items()}
    if isinstance(value, list):
        if path in _REAL_MATRICES:
            plain = _plain_texts(value)
            if plain is not None:
                return ParsedFloats(plain)
        return [_untag(item, f"{path}[]") for item in value]
    if type(value) is str and value.startswith(_TAG):
        return FloatText(value[1:])
    return value


def _plain_texts(value: list) -> list | None:
    """``value`` (nested lists) with the tags taken off its float literals; None when it
    holds anything but ints, tagged floats and lists (a string of the file, a table)."""
    out = []
    for item in value:
        if type(item) is list:
            if item and all(type(x) is int or (type(x) is str and x[:1] == _TAG)
                            for x in item):
                out.append([x[1:] if type(x) is str else x for x in item])
                continue
            inner = _plain_texts(item)
            if inner is None:
                return None
            out.append(inner)
        elif type(item) is int:
            out.append(item)
        elif type(item) is str and item[:1] == _TAG:
            out.append(item[1:])
        else:
            return None
    return out


def _repeated_path(tree, where: str = "") -> str | None:
    """The dotted path of the first repeated key in a JSON tree, or None."""
    if isinstance(tree, dict):
        for key, value in tree.items():
            path = f"{where}.{key}" if where else key
            if isinstance(value, _Repeated):
                return path
            found = _repeated_path(value, path)
            if found:
                return found
    elif isinstance(tree, list):
        for i, value in enumerate(tree):
            if isinstance(value, dict | list):
                found = _repeated_path(value, f"{where}[{i}]")
                if found:
                    return found
    return None


def _parse(text: str, *, format: str) -> dict:
    if not isinstance(text, str):
        found = type(text).__name__ + (" (decode it to str first)"
                                       if isinstance(text, bytes | bytearray) else "")
        raise InvalidInputError("text", expected="a str", found=found)
    if format == "json":
        repeated: list[str] = []  # the tree is searched for the path only after one
        # Float literals come back tagged (one C-level string concatenation each, not a
        # FloatText object), unless the text could hold a tagged-looking string itself.
        tagged = not _NUL_ESCAPE.search(text)
        try:
            tree = json.loads(text, parse_float=_TAG.__add__ if tagged else FloatText,
                              parse_constant=FloatText,
                              object_pairs_hook=lambda pairs: _unique_keys(pairs, repeated))
        except json.JSONDecodeError as exc:
            raise InvalidInputError("file", expected="valid JSON",
                                    found=f"{exc.msg} at line {exc.lineno} column {exc.colno}"
                                    ) from None
        except (ValueError, RecursionError) as exc:  # a 5000-digit integer; deep nesting
            raise InvalidInputError("file", expected="valid JSON of readable size",
                                    found=_beyond(exc)) from None
        if repeated:
            raise InvalidInputError(_repeated_path(tree), expected="each key once in its "
                                    "object", found="the key again")
        if tagged:
            tree = _untag(tree, "")
    elif format == "toml":
        try:
            tree = toml_loads(text)
        except tomllib.TOMLDecodeError as exc:
            raise InvalidInputError("file", expected="valid TOML", found=str(exc)) from None
        except (ValueError, RecursionError) as exc:
            raise InvalidInputError("file", expected="valid TOML of readable size",
                                    found=_beyond(exc)) from None
    else:
        raise InvalidInputError("format", expected="toml or json", found=show(format))
    if not isinstance(tree, dict):
        raise InvalidInputError("file", expected="a table at the top level",
                                found=type(tree).__name__)
    return tree


def toml_loads(text: str) -> dict:
    """Parse TOML with float literals kept as :class:`~qigraph.rational.FloatText`,
    in time linear in the size of large numeric arrays.

    tomllib takes about 2 us per value, so a 3,000 x 3,000 matrix would take 20 s.  A
    top-level ``key = [...]`` whose text holds only numbers, brackets, commas and
    white space (the way matrices are written) is read instead by the JSON parser,
    after the two spellings TOML allows there and JSON does not (a trailing comma, a
    leading ``+``) are rewritten; every number JSON reads there, TOML reads the same.
    Any other array, or one the JSON parser refuses, is left to tomllib, so errors are
    tomllib's.

    Examples
    --------
    >>> toml_loads('A = [[1, 2.5], [+3, 4,],]')
    {'A': [[1, 2.5], [3, 4]]}
    """
    if len(text) < _FAST_TOML_BYTES:
        return tomllib.loads(text, parse_float=FloatText)
    nonce = f"\ue000qigraph-{secrets.token_hex(8)}-"
    arrays: dict[str, list] = {}
    parts, pos = [], 0
    for start, end, path in _numeric_arrays(text):
        real = path in _REAL_MATRICES
        value = _json_array(text[start:end], floats=str if real else FloatText)
        if real and value is not None:
            value = ParsedFloats(value)
        if value is None:
            continue
        token = f"{nonce}{len(arrays)}"
        arrays[token] = value
        parts += [text[pos:start], json.dumps(token), "\n" * text.count("\n", start, end)]
        pos = end
    if not arrays:
        return tomllib.loads(text, parse_float=FloatText)
    parts.append(text[pos:])
    return _substitute(tomllib.loads("".join(parts), parse_float=FloatText), arrays)


_FAST_TOML_BYTES = 1 << 16
"""TOML texts at least this long look for large numeric arrays to read fast."""

_KEY = r"""(?:[A-Za-z0-9_-]+|"(?:[^"\\\n]|\\.)*"|'[^'\n]*')"""
_DOTTED = rf"{_KEY}(?:[ \t]*\.[ \t]*{_KEY})*"
_SCAN = re.compile(
    rf"(?P<table>^[ \t]*\[(?P<aot>\[)?[ \t]*(?P<name>{_DOTTED})[ \t]*\]\]?[ \t]*(?=[#\n]|$))|"
    rf"(?P<kv>^[ \t]*(?P<key>{_DOTTED})[ \t]*=[ \t]*(?=\[))|"
    r'''(?P<quote>"""|\'\'\'|"|')|(?P<comment>\#)''', re.MULTILINE)
_STRING_END = {'"""': re.compile(r'(?:[^\\]|\\.)*?"""(?!")', re.DOTALL),
               "'''": re.compile(r"(?:.)*?'''(?!')", re.DOTALL),
               '"': re.compile(r'(?:[^"\\\n]|\\.)*"'),
               "'": re.compile(r"[^'\n]*'")}
_NUMERIC_RUN = re.compile(r'(?:[\[\]0-9eE.+\-,\s]+|"[01]*")*')  # and compact binary rows
_BRACKET = re.compile(r"[\[\]]")
_TRAILING_COMMA = re.compile(r",\s*\]")
_LEADING_PLUS = re.compile(r"(?<=[\[,\s])\+")


def _json_array(body: str, *, floats=FloatText):
    """The array as JSON reads it, after TOML's trailing commas and leading plus signs
    are taken out (only when JSON refuses it as it is: those scans cost as much as the
    parse); None when it is not JSON even then (tomllib then reads it, or says why not).
    """
    for attempt in (body, None):
        if attempt is None:
            attempt = _TRAILING_COMMA.sub("]", _LEADING_PLUS.sub("", body))
        try:
            return json.loads(attempt, parse_float=floats)
        except (ValueError, RecursionError):
            continue
    return None


_REAL_MATRICES = frozenset(f"plant.{name}" for name in "ABCDH")
"""The keys whose float literals the fast reader keeps as plain ``str`` in a
:class:`~qigraph.rational.ParsedFloats`: matrices of exact numbers, where a string is read
as the float literal of the same text."""


def _numeric_arrays(text: str):
    """Spans ``(start, end, path)`` of the top-level array values made only of numbers and
    of strings of 0s and 1s (the compact rows of binary matrices), which JSON reads as
    TOML does; ``path`` is the dotted key (``plant.A``), None inside an array of tables."""
    pos, table = 0, ""
    while True:
        m = _SCAN.search(text, pos)
        if m is None:
            return
        if m["table"]:
            table = None if m["aot"] else _dotted(m["name"])
            pos = m.end()
        elif m["quote"]:
            end = _STRING_END[m["quote"]].match(text, m.end())
            if end is None:
                return  # an unterminated string: tomllib says so
            pos = end.end()
        elif m["comment"]:
            newline = text.find("\n", m.end())
            if newline < 0:
                return
            pos = newline
        else:
            start = m.end()
            run = _NUMERIC_RUN.match(text, start)
            depth, end = 0, None
            for b in _BRACKET.finditer(text, start, run.end()):
                depth += 1 if b.group() == "[" else -1
                if depth == 0:
                    end = b.end()
                    break
            if end is None or end - start < _FAST_TOML_BYTES // 4:
                pos = start + 1
                continue
            key = _dotted(m["key"])
            yield start, end, (None if table is None else f"{table}.{key}" if table else key)
            pos = end


def _dotted(text: str) -> str:
    """A TOML dotted key as one string with its parts unquoted (``"plant" . A`` is
    ``plant.A``; a part with a dot or escapes is left quoted, which matches nothing)."""
    parts = re.findall(r"""[A-Za-z0-9_-]+|"(?:[^"\\\n]|\\.)*"|'[^'\n]*'""", text)
    return ".".join(p[1:-1] if p[0] in "\"'" and "." not in p and "\\" not in p else p
                    for p in parts)


def _substitute(tree, arrays: dict):
    if isinstance(tree, dict):
        return {k: arrays[v] if isinstance(v, str) and v in arrays else _substitute(v, arrays)
                for k, v in tree.items()}
    if isinstance(tree, list) and tree and isinstance(tree[0], dict):
        return [_substitute(v, arrays) for v in tree]
    return tree


def _beyond(exc: Exception) -> str:
    if isinstance(exc, RecursionError):
        return "arrays or tables nested too deeply"
    limit = sys.get_int_max_str_digits()
    return f"an integer of more than {limit} digits" if "digits" in str(exc) else str(exc)


def _problem(tree: dict) -> Problem:
    require_keys(tree, "", required=("plant", "structure"), optional=("control",))
    plant_tree = require_table(tree["plant"], "plant")
    require_keys(plant_tree, "plant", required=("A", "B"), optional=("C", "D", "H"))
    try:
        plant = Plant(plant_tree["A"], plant_tree["B"], plant_tree.get("C"),
                      D=plant_tree.get("D"), H=plant_tree.get("H"))
    except InvalidInputError as exc:
        raise exc.within(prefix="plant") from None
    structure = _structure(require_table(tree["structure"], "structure"), plant)
    control = None
    if "control" in tree:
        from .synthesis.control import Control

        try:
            control = Control.from_dict(require_table(tree["control"], "control"), plant=plant)
        except InvalidInputError as exc:
            raise exc.within(prefix="control") from None
    return Problem(plant, structure, control=control)


def _structure(tree: dict, plant: Plant) -> InformationStructure:
    """The ``[structure]`` table, read by its class in the registry
    (:mod:`qigraph.classes.registry`)."""
    from .classes import get_class

    spec = get_class(tree.get("type"), key="structure.type")
    m, p = plant.m, plant.p
    if "horizon" not in tree:
        raise InvalidInputError("structure.horizon", expected="a value",
                                found="nothing (missing)")
    N = check_horizon(tree["horizon"], key="structure.horizon")
    check_stacked(inputs=m, outputs=p, horizon=N, key="structure.horizon")
    try:
        return spec.read(tree, horizon=N, inputs=m, outputs=p)
    except InvalidInputError as exc:
        raise exc.within(prefix="structure") from None


# -- writing -----------------------------------------------------------------------------

def _structure_tree(structure: InformationStructure) -> dict:
    """The ``[structure]`` table of ``structure``, written by its class."""
    from .classes import get_class

    return get_class(structure.kind).write(structure)


def _toml(tree: dict) -> str:
    """A TOML document for the problem tree (tables of scalars, matrices, arrays of tables)."""
    lines: list[str] = []
    for name, table in tree.items():
        _tomlrequire_table(name, table, lines)
    return "\n".join(lines)


def _tomlrequire_table(name: str, table: dict, lines: list[str]) -> None:
    plain = {k: v for k, v in table.items() if not _is_table_array(v) and not isinstance(v, dict)}
    lines.append(f"[{name}]")
    lines += [f"{k} = {_toml_value(v)}" for k, v in plain.items()]
    for k, v in table.items():
        if _is_table_array(v):
            for item in v:
                lines += ["", f"[[{name}.{k}]]"]
                lines += [f"{ik} = {_toml_value(iv)}" for ik, iv in item.items()]
    lines.append("")
    for k, v in table.items():
        if isinstance(v, dict):
            _tomlrequire_table(f"{name}.{k}", v, lines)


def _is_table_array(value) -> bool:
    return isinstance(value, list) and bool(value) and all(isinstance(x, dict) for x in value)


def _toml_value(value) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, str):
        return json.dumps(value)
    if isinstance(value, list):
        return "[" + ", ".join(_toml_value(v) for v in value) + "]"
    raise TypeError(f"cannot write {type(value).__name__} to TOML")
