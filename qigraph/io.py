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
import math
import os
import re
import secrets
import sys
import tomllib
from pathlib import Path

import numpy as np

from . import classes
from .errors import InvalidInputError, require_keys, require_table
from .limits import check_horizon, check_stacked, read_text
from .output import write_output
from .plant import Plant, as_plant, require_compatible
from .rational import FloatText, show
from .structure import InformationStructure

__all__ = ["Problem", "load", "loads", "load_sections", "dump", "dumps", "format_of",
           "toml_loads"]

STRUCTURE_TYPES = {
    "blocks": ("blocks",),
    "sensing": ("S",),
    "sensing-communication": ("S", "Z"),
    "delays": ("delays",),
    "time-varying-delays": ("delays",),
    "events": ("measure", "receive", "forget"),
}
"""Each structure type and its fields (besides ``type`` and ``horizon``)."""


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
        plant = {key: self.plant.rational(key).rows() for key in "ABCDH"}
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

def _unique_keys(pairs: list) -> dict:
    """A JSON object, refusing a repeated key (which would hide one of its values): the
    key is marked, and :func:`_parse` names it with its full path."""
    out = {}
    for key, value in pairs:
        if key in out:
            out[key] = _Repeated(key)
            continue
        out[key] = value
    return out


class _Repeated:
    """The value of a key given twice in one JSON object."""

    __slots__ = ("key",)

    def __init__(self, key: str):
        self.key = key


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
        try:
            tree = json.loads(text, parse_float=FloatText, parse_constant=FloatText,
                              object_pairs_hook=_unique_keys)
        except json.JSONDecodeError as exc:
            raise InvalidInputError("file", expected="valid JSON",
                                    found=f"{exc.msg} at line {exc.lineno} column {exc.colno}"
                                    ) from None
        except (ValueError, RecursionError) as exc:  # a 5000-digit integer; deep nesting
            raise InvalidInputError("file", expected="valid JSON of readable size",
                                    found=_beyond(exc)) from None
        if "\"" in text and _repeated_path(tree) is not None:
            raise InvalidInputError(_repeated_path(tree), expected="each key once in its "
                                    "object", found="the key again")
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
    for start, end in _numeric_arrays(text):
        body = _TRAILING_COMMA.sub("]", _LEADING_PLUS.sub("", text[start:end]))
        try:
            value = json.loads(body, parse_float=FloatText)
        except (ValueError, RecursionError):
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
_SCAN = re.compile(
    rf"(?P<kv>^[ \t]*{_KEY}(?:[ \t]*\.[ \t]*{_KEY})*[ \t]*=[ \t]*(?=\[))|"
    r'''(?P<quote>"""|\'\'\'|"|')|(?P<comment>\#)''', re.MULTILINE)
_STRING_END = {'"""': re.compile(r'(?:[^\\]|\\.)*?"""(?!")', re.DOTALL),
               "'''": re.compile(r"(?:.)*?'''(?!')", re.DOTALL),
               '"': re.compile(r'(?:[^"\\\n]|\\.)*"'),
               "'": re.compile(r"[^'\n]*'")}
_NUMERIC_RUN = re.compile(r"[\[\]0-9eE.+\-,\s]*")
_BRACKET = re.compile(r"[\[\]]")
_TRAILING_COMMA = re.compile(r",\s*\]")
_LEADING_PLUS = re.compile(r"(?<=[\[,\s])\+")


def _numeric_arrays(text: str):
    """Spans ``(start, end)`` of the top-level array values made only of numbers."""
    pos = 0
    while True:
        m = _SCAN.search(text, pos)
        if m is None:
            return
        if m["quote"]:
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
            yield start, end
            pos = end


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
    kind = tree.get("type")
    if not isinstance(kind, str) or kind not in STRUCTURE_TYPES:
        raise InvalidInputError("structure.type", expected="one of " + ", ".join(STRUCTURE_TYPES),
                                found=show(kind) if kind is not None else "no type")
    fields = STRUCTURE_TYPES[kind]
    if kind == "events":
        require_keys(tree, "structure", required=("type", "horizon"), optional=fields)
    else:
        require_keys(tree, "structure", required=("type", "horizon", *fields), optional=())
    m, p = plant.m, plant.p
    N = check_horizon(tree["horizon"], key="structure.horizon")
    check_stacked(inputs=m, outputs=p, horizon=N, key="structure.horizon")
    shape = f"shape ({m}, {p}) (inputs x outputs of the plant)"
    try:
        if kind == "blocks":
            return InformationStructure.from_blocks(_blocks(tree["blocks"], m=m, p=p, N=N),
                                                    horizon=N, inputs=m, outputs=p)
        if kind in ("sensing", "sensing-communication"):
            S = _binary(tree["S"], "S", shape=(m, p), expected=shape)
            if kind == "sensing":
                return classes.sensing(S, horizon=N)
            Z = _binary(tree["Z"], "Z", shape=(m, m),
                        expected=f"shape ({m}, {m}) (inputs x inputs)")
            return classes.sensing_communication(S, Z, horizon=N)
        if kind == "events":
            for name in fields:
                if not isinstance(tree.get(name, []), list):
                    raise InvalidInputError(name, expected="an array of events",
                                            found=type(tree[name]).__name__)
            return classes.events(horizon=N, inputs=m, outputs=p,
                                  **{name: tree.get(name, []) for name in fields})
        if kind == "delays":
            _check_delay_shape(tree["delays"], "delays", m=m, p=p)
            return classes.delays(tree["delays"], horizon=N)
        mats = tree["delays"]
        if isinstance(mats, list) and len(mats) == N:
            for k, e in enumerate(mats):
                _check_delay_shape(e, f"delays[{k}]", m=m, p=p)
        return classes.time_varying_delays(mats, horizon=N)
    except InvalidInputError as exc:
        raise exc.within(prefix="structure") from None


def _blocks(items, *, m: int, p: int, N: int) -> dict:
    if not isinstance(items, list):
        raise InvalidInputError("blocks", expected="an array of tables {k, j, S}",
                                found=type(items).__name__)
    out = {}
    for i, item in enumerate(items):
        key = f"blocks[{i}]"
        item = require_table(item, key)
        require_keys(item, key, required=("k", "j", "S"), optional=())
        k, j = item["k"], item["j"]
        for name, value in (("k", k), ("j", j)):
            if isinstance(value, bool) or not isinstance(value, int):
                raise InvalidInputError(f"{key}.{name}", expected="an integer", found=show(value))
        if j > k:
            raise InvalidInputError(f"{key}", expected="j <= k (causality)",
                                    found=f"k = {show(k)}, j = {show(j)}")
        if not (0 <= j and k <= N - 1):
            raise InvalidInputError(f"{key}", expected=f"0 <= j <= k <= {N - 1} (horizon {N})",
                                    found=f"k = {show(k)}, j = {show(j)}")
        if (k, j) in out:
            raise InvalidInputError(f"{key}", expected="each block (k, j) listed once",
                                    found=f"block ({k}, {j}) again")
        out[(k, j)] = _binary(item["S"], f"{key}.S", shape=(m, p),
                              expected=f"shape ({m}, {p}) (inputs x outputs of the plant)")
    return out


def _binary(value, key: str, *, shape: tuple[int, int], expected: str) -> np.ndarray:
    if not isinstance(value, list) or any(not isinstance(r, list) for r in value):
        raise InvalidInputError(key, expected="a matrix (an array of rows)",
                                found=type(value).__name__)
    found_shape = (len(value), len(value[0]) if value else 0)
    if found_shape != shape or any(len(r) != shape[1] for r in value):
        lengths = [len(r) for r in value]
        raise InvalidInputError(key, expected=expected,
                                found=f"shape {found_shape}" if len(set(lengths)) <= 1
                                else f"rows of lengths {lengths}")
    if {type(x) for row in value for x in row} <= {int}:  # the usual file: one fast pass
        try:
            array = np.array(value, dtype=np.int64).reshape(shape)
        except OverflowError:  # an integer beyond int64: certainly not 0 or 1, said below
            array = None
        if array is not None and ((array == 0) | (array == 1)).all():
            return array == 1
    for i, row in enumerate(value):
        for j, x in enumerate(row):
            if isinstance(x, bool) or x not in (0, 1) or isinstance(x, float):
                raise InvalidInputError(f"{key}[{i}][{j}]", expected="0 or 1", found=show(x))
    return np.array(value, dtype=int) == 1


def _check_delay_shape(value, key: str, *, m: int, p: int) -> None:
    if isinstance(value, list) and all(isinstance(r, list) for r in value):
        if len(value) != m or any(len(r) != p for r in value):
            raise InvalidInputError(
                key, expected=f"shape ({m}, {p}) (inputs x outputs of the plant)",
                found=f"{len(value)} rows of lengths {[len(r) for r in value]}")






# -- writing -----------------------------------------------------------------------------

def _int_rows(M: np.ndarray) -> list[list[int]]:
    return np.asarray(M, dtype=int).tolist()


def _delay_rows(M: np.ndarray) -> list[list]:
    return [["inf" if math.isinf(x) else int(x) for x in row] for row in M]


def _structure_tree(st: InformationStructure) -> dict:
    tree: dict = {"type": st.kind, "horizon": st.horizon}
    par = st.parameters
    if st.kind == "sensing":
        tree["S"] = _int_rows(par["S"])
    elif st.kind == "sensing-communication":
        tree["S"], tree["Z"] = _int_rows(par["S"]), _int_rows(par["Z"])
    elif st.kind == "delays":
        tree["delays"] = _delay_rows(par["delays"])
    elif st.kind == "time-varying-delays":
        tree["delays"] = [_delay_rows(e) for e in par["delays"]]
    elif st.kind == "events":
        tree.update({name: [list(e) for e in par[name]] for name in STRUCTURE_TYPES["events"]})
    else:
        tree["type"] = "blocks"
        tree["blocks"] = [{"k": k, "j": j, "S": _int_rows(block)}
                          for (k, j), block in st.nonzero_blocks().items()]
    return tree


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
