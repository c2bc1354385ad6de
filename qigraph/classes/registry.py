r"""The registry of structure classes: one object per class, from which the file reader
and writer, :func:`qigraph.check` (``auto`` and ``corollary``), the command line's
messages, :mod:`qigraph.strategies`, the file-format table of the docs and the tests all
derive.

A class is a :class:`StructureClass`: its name (the ``type`` of a problem file), its
builder, the fields of its ``[structure]`` table, and optionally its reduced test, its
closure within the class, its hypothesis strategy and one line for the docs.  The six
built-in classes are registered exactly as a user's class is, with
:func:`register_class`; a separate package ships a class through the entry-point group
``qigraph.classes`` (each entry point loads a :class:`StructureClass`, or a function of no
arguments that registers its classes), loaded the first time a class is looked up.

Examples
--------
A class of structures in which every input knows every output from ``lag`` steps on:

>>> import numpy as np, qigraph as qg
>>> def build(*, horizon, inputs, outputs, lag):
...     return qg.delays(np.full((inputs, outputs), lag), horizon=horizon)
>>> spec = qg.register_class("uniform-lag", build, summary="every output after lag steps")
>>> problem = qg.loads('''
... [plant]
... A = [[0]]
... B = [[1]]
... [structure]
... type = "uniform-lag"
... horizon = 3
... lag = 1
... ''')
>>> problem.structure.kind, dict(problem.structure.parameters)
('uniform-lag', {'lag': 1})
>>> qg.check(problem.plant, problem.structure).qi
True
>>> problem.to_dict()["structure"]
{'type': 'uniform-lag', 'horizon': 3, 'lag': 1}
>>> qg.classes.unregister_class("uniform-lag")
"""

from __future__ import annotations

import math
import threading
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from fractions import Fraction

import numpy as np

from ..errors import InvalidInputError, require_keys
from ..rational import FloatText, as_fraction, format_rational, show
from ..structure import InformationStructure

__all__ = ["ENTRY_POINT_GROUP", "Field", "StructureClass", "register_class", "unregister_class",
           "get_class", "class_names", "classes", "rebuild", "make", "exact_value",
           "tree_value", "reduced_tests", "class_closures"]

ENTRY_POINT_GROUP = "qigraph.classes"
"""The entry-point group through which a separate package ships structure classes."""


@dataclass(frozen=True)
class Field:
    """One key of a class's ``[structure]`` table.

    Attributes
    ----------
    name : str
        The key, and the builder's keyword.
    read : callable
        ``read(value, *, key, inputs, outputs, horizon)``: the builder's argument from the
        file's value (raises :class:`~qigraph.InvalidInputError` naming ``key``).
    write : callable
        ``write(value)``: the file's value from the structure's parameter.
    required : bool
        Whether the key must be given.
    default : object
        The value when an optional key is missing.
    doc : str
        What the key holds, for the docs.
    """

    name: str
    read: Callable
    write: Callable
    required: bool = True
    default: object = None
    doc: str = ""


@dataclass(frozen=True)
class StructureClass:
    r"""A class of information structures.

    Attributes
    ----------
    name : str
        The ``type`` of a problem file, and :attr:`InformationStructure.kind`.
    build : callable
        ``build(*, horizon, inputs, outputs, **parameters) -> InformationStructure``.
    fields : tuple of Field or None
        The keys of the ``[structure]`` table besides ``type`` and ``horizon``.  None: any
        keys, each passed to ``build`` as read, with numbers exact (ints, and Fractions
        for float literals and rational strings) and arrays as lists.
    reduced_test : callable or None
        ``test(structure, deltas, *, n) -> (count, violations)``: a test on the class's
        parameters equivalent to Theorem 1 (``violations`` one per violated entry, or
        :class:`~qigraph.classes.EntryViolations`).  ``auto`` uses it.
    closure : callable or None
        ``closure(structure, deltas)``: the least QI structure containing ``structure``,
        as a structure of this class (when that is the QI closure).
    strategy : callable or None
        ``strategy(*, inputs, outputs, horizon, density)``: a hypothesis strategy of
        parameter dictionaries for ``build`` (:func:`qigraph.strategies.structures`).
    summary : str
        One line for the docs' table: what :math:`S_{k,j}` is.
    test_name : str
        The reduced test's name (``"Corollary 1"``), for reports and docs.
    write_tree : callable or None
        ``write_tree(structure) -> dict``: the table's keys besides ``type`` and
        ``horizon``, for a class whose file form is not its parameters (``blocks``).
    """

    name: str
    build: Callable
    fields: tuple[Field, ...] | None = None
    reduced_test: Callable | None = None
    closure: Callable | None = None
    strategy: Callable | None = None
    summary: str = ""
    test_name: str = ""
    write_tree: Callable | None = None
    builtin: bool = field(default=False, compare=False)

    def keys(self) -> tuple[tuple[str, ...], tuple[str, ...]]:
        """The required and optional keys of the ``[structure]`` table."""
        if self.fields is None:
            return ("type", "horizon"), ()
        return (("type", "horizon", *(f.name for f in self.fields if f.required)),
                tuple(f.name for f in self.fields if not f.required))

    def read(self, tree: Mapping, *, horizon: int, inputs: int, outputs: int
             ) -> InformationStructure:
        """The structure of a ``[structure]`` table of this class (keys checked)."""
        required, optional = self.keys()
        if self.fields is not None:
            require_keys(tree, "", required=required, optional=optional)
            parameters = {f.name: (f.read(tree[f.name], key=f.name, inputs=inputs,
                                          outputs=outputs, horizon=horizon)
                                   if f.name in tree else f.default) for f in self.fields}
        else:
            require_keys(tree, "", required=required,
                         optional=tuple(k for k in tree if k not in required))
            parameters = {k: exact_value(v, key=k) for k, v in tree.items()
                          if k not in ("type", "horizon")}
        return make(self, parameters, horizon=horizon, inputs=inputs, outputs=outputs)

    def write(self, structure: InformationStructure) -> dict:
        """The ``[structure]`` table of ``structure`` (of this class)."""
        if self.write_tree is not None:
            return {"type": self.name, "horizon": structure.horizon,
                    **self.write_tree(structure)}
        tree: dict = {"type": self.name, "horizon": structure.horizon}
        par = structure.parameters
        if self.fields is None:
            tree.update({k: tree_value(v) for k, v in par.items()})
        else:
            tree.update({f.name: f.write(par[f.name]) for f in self.fields})
        return tree


_CLASSES: dict[str, StructureClass] = {}
_LOCK = threading.Lock()
_entry_points_loaded = False


def register_class(name: str, build: Callable, *, fields: tuple[Field, ...] | None = None,
                   reduced_test: Callable | None = None, closure: Callable | None = None,
                   strategy: Callable | None = None, summary: str = "", test_name: str = "",
                   write_tree: Callable | None = None, replace: bool = False,
                   builtin: bool = False) -> StructureClass:
    """Register a class of information structures under ``name``.

    After it, a problem file with ``type = name`` loads (its other ``[structure]`` keys
    are passed to ``build``: through ``fields`` when given, else as read, numbers exact),
    :func:`qigraph.check` uses ``reduced_test`` for ``auto`` and ``corollary``, and
    :meth:`qigraph.Problem.to_dict` writes the class name and parameters back.

    Parameters
    ----------
    name : str
        The class's name: the ``type`` of a problem file.
    build : callable
        ``build(*, horizon, inputs, outputs, **parameters) -> InformationStructure``.
    fields, reduced_test, closure, strategy, summary, test_name, write_tree
        As the attributes of :class:`StructureClass`.
    replace : bool
        Whether an existing class of that name may be replaced.

    Returns
    -------
    StructureClass

    Raises
    ------
    InvalidInputError
        For a name already taken (without ``replace``), or arguments of the wrong kind.
    """
    if not isinstance(name, str) or not name or name != name.strip() or "." in name:
        raise InvalidInputError("name", expected="a non-empty class name without dots or "
                                "surrounding blanks", found=show(name))
    for what, value in (("build", build), ("reduced_test", reduced_test), ("closure", closure),
                        ("strategy", strategy), ("write_tree", write_tree)):
        if value is not None and not callable(value):
            raise InvalidInputError(what, expected="a function", found=type(value).__name__)
    if build is None:
        raise InvalidInputError("build", expected="a function", found="None")
    if fields is not None and not all(isinstance(f, Field) for f in fields):
        raise InvalidInputError("fields", expected="a tuple of qigraph.classes.Field or None",
                                found=type(fields).__name__)
    spec = StructureClass(name=name, build=build, fields=None if fields is None else
                          tuple(fields), reduced_test=reduced_test, closure=closure,
                          strategy=strategy, summary=summary, test_name=test_name,
                          write_tree=write_tree, builtin=builtin)
    with _LOCK:
        if name in _CLASSES and not replace:
            raise InvalidInputError("name", expected="a class name not yet registered (or "
                                    "replace=True)", found=f"{name!r}, already registered")
        _CLASSES[name] = spec
    return spec


def unregister_class(name: str) -> None:
    """Remove a class registered by :func:`register_class` (not a built-in one)."""
    with _LOCK:
        spec = _CLASSES.get(name)
        if spec is None or spec.builtin:
            raise InvalidInputError("name", expected="a registered class that is not built in",
                                    found=show(name))
        del _CLASSES[name]


def classes() -> dict[str, StructureClass]:
    """Every registered class, by name, in registration order (built-in ones first)."""
    _load_entry_points()
    return dict(_CLASSES)


def class_names() -> tuple[str, ...]:
    """The names of the registered classes, and ``"blocks"`` first."""
    return tuple(classes())


def get_class(name, *, key: str = "kind") -> StructureClass:
    """The class registered as ``name``.

    Raises
    ------
    InvalidInputError
        Naming ``key`` and listing the registered classes.
    """
    spec = _CLASSES.get(name) if isinstance(name, str) else None
    if spec is None:
        _load_entry_points()
        spec = _CLASSES.get(name) if isinstance(name, str) else None
    if spec is None:
        raise InvalidInputError(key, expected="one of " + ", ".join(_CLASSES),
                                found=show(name) if name is not None else "no type")
    return spec


def reduced_tests() -> dict[str, Callable]:
    """``{name: reduced_test}`` of the classes that have one."""
    return {n: c.reduced_test for n, c in classes().items() if c.reduced_test is not None}


def class_closures() -> dict[str, Callable]:
    """``{name: closure}`` of the classes whose QI closure stays in the class."""
    return {n: c.closure for n, c in classes().items() if c.closure is not None}


def make(spec: StructureClass, parameters: Mapping, *, horizon: int, inputs: int,
         outputs: int) -> InformationStructure:
    """``spec.build(...)``, recorded as a structure of class ``spec.name`` with
    ``parameters`` (a user's builder may return any structure of the right sizes)."""
    out = spec.build(horizon=horizon, inputs=inputs, outputs=outputs, **parameters)
    if not isinstance(out, InformationStructure):
        raise InvalidInputError(f"class {spec.name!r}", expected="a builder that returns a "
                                "qigraph.InformationStructure", found=type(out).__name__)
    if (out.horizon, out.inputs, out.outputs) != (horizon, inputs, outputs):
        raise InvalidInputError(
            f"class {spec.name!r}", expected=f"a structure with (horizon, inputs, outputs) = "
            f"{(horizon, inputs, outputs)}", found=str((out.horizon, out.inputs, out.outputs)))
    if out.kind == spec.name:
        return out
    return InformationStructure._lazy(out.packed, horizon=horizon, inputs=inputs,
                                      outputs=outputs, kind=spec.name, parameters=parameters)


def rebuild(kind: str, parameters, *, horizon: int, inputs: int, outputs: int
            ) -> InformationStructure:
    """The structure of class ``kind`` that ``parameters`` (as in
    :attr:`InformationStructure.parameters`) give: how the constructor checks class data
    against matrices, and how a class structure is unpickled.

    Examples
    --------
    >>> import qigraph as qg
    >>> rebuild("sensing", {"S": [[1]]}, horizon=2, inputs=1, outputs=1) == qg.sensing(
    ...     [[1]], horizon=2)
    True
    >>> rebuild("ring", {}, horizon=2, inputs=1, outputs=1)
    Traceback (most recent call last):
        ...
    qigraph.errors.InvalidInputError: kind: expected one of blocks, sensing, sensing-communication, delays, time-varying-delays, events, found 'ring'
    """
    spec = get_class(kind)
    if not isinstance(parameters, Mapping):
        raise InvalidInputError("parameters", expected="a mapping", found=type(parameters).__name__)
    if spec.fields is None:
        given = dict(parameters)
    else:
        missing = [f.name for f in spec.fields if f.required and f.name not in parameters]
        if missing:
            raise InvalidInputError("parameters", expected=f"the keys "
                                    f"{', '.join(f.name for f in spec.fields)} of class "
                                    f"{kind!r}", found=f"keys {sorted(parameters)}")
        given = {f.name: _thawed(parameters.get(f.name, f.default)) for f in spec.fields}
    return make(spec, given, horizon=horizon, inputs=inputs, outputs=outputs)


def _thawed(value):
    """A frozen parameter (tuples, read-only arrays) as a builder takes it."""
    if isinstance(value, tuple):
        return [_thawed(v) for v in value]
    return value


def exact_value(value, *, key: str):
    """A value of a ``[structure]`` key of a class without fields, as its builder gets it:
    ints stay ints, a float literal becomes its exact Fraction, strings stay strings,
    arrays and tables recursively."""
    if isinstance(value, FloatText):
        return as_fraction(value, key=key)
    if isinstance(value, list):
        return [exact_value(v, key=f"{key}[{i}]") for i, v in enumerate(value)]
    if isinstance(value, dict):
        return {k: exact_value(v, key=f"{key}.{k}") for k, v in value.items()}
    return value


def tree_value(value):
    """A parameter as a file's value: exact numbers (:func:`~qigraph.rational.format_rational`),
    arrays and tuples as lists, booleans of binary matrices as 0 and 1."""
    if isinstance(value, Mapping):
        return {k: tree_value(v) for k, v in value.items()}
    if isinstance(value, np.ndarray):
        if value.dtype == bool:
            return value.astype(int).tolist()
        return [tree_value(v) for v in value.tolist()]
    if isinstance(value, list | tuple):
        return [tree_value(v) for v in value]
    if isinstance(value, bool | str) or value is None:
        return value
    if isinstance(value, Fraction):
        return format_rational(value)
    if isinstance(value, float) and math.isinf(value):
        return "inf"
    if isinstance(value, float) and value == int(value):
        return int(value)
    if isinstance(value, np.integer):
        return int(value)
    return value


def _load_entry_points() -> None:
    global _entry_points_loaded
    if _entry_points_loaded:
        return
    _entry_points_loaded = True
    from importlib.metadata import entry_points

    for ep in entry_points(group=ENTRY_POINT_GROUP):
        try:
            loaded = ep.load()
            if isinstance(loaded, StructureClass):
                if loaded.name not in _CLASSES:
                    _CLASSES[loaded.name] = loaded
            elif callable(loaded):
                loaded()
        except Exception as exc:  # noqa: BLE001 - a broken plug-in must not break qigraph
            import warnings

            warnings.warn(f"qigraph: the structure class entry point {ep.name!r} "
                          f"({ep.value}) failed to load: {type(exc).__name__}: {exc}",
                          stacklevel=2)
