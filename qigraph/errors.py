"""Exceptions raised by qigraph.

Every error about bad input is an :class:`InvalidInputError`, a subclass of the
builtin :class:`ValueError`, that names where the input came from, the key that is
wrong, what was expected and what was found.  The command line turns it into one
line and exit code 2.
"""

from __future__ import annotations

from collections.abc import Mapping

__all__ = ["MAX_FOUND", "QIGraphError", "InvalidInputError", "require_keys", "require_table"]


MAX_FOUND = 160
"""What an error message shows of the input found, in characters: longer texts (a
matrix's row lengths, a value of thousands of digits) are cut there, with their length."""


class QIGraphError(Exception):
    """Base class of every exception qigraph raises on purpose."""


class InvalidInputError(QIGraphError, ValueError):
    """An input does not meet its contract.

    Parameters
    ----------
    key : str
        Dotted path of the offending item, e.g. ``"plant.B"`` or
        ``"structure.blocks[2].S"``.
    expected : str
        What the contract asks for.
    found : str
        What was given instead.
    source : str, optional
        The file (or other origin) of the input; ``None`` for Python objects.

    Examples
    --------
    >>> err = InvalidInputError("plant.B", expected="3 rows", found="2 rows", source="ex.toml")
    >>> str(err)
    'ex.toml: plant.B: expected 3 rows, found 2 rows'
    >>> isinstance(err, ValueError)
    True
    >>> len(str(InvalidInputError("A", expected="x", found="9" * 5000)))
    162
    """

    def __init__(self, key: str, *, expected: str, found: str, source: str | None = None):
        if len(found) > MAX_FOUND:
            found = f"{found[:MAX_FOUND - 40]}... ({len(found)} characters)"
        self.key = key
        self.expected = expected
        self.found = found
        self.source = source
        where = f"{source}: " if source else ""
        super().__init__(f"{where}{key}: expected {expected}, found {found}")

    def within(self, *, prefix: str = "", source: str | None = None) -> InvalidInputError:
        """Return the same error seen from an enclosing context.

        Examples
        --------
        >>> InvalidInputError("B", expected="x", found="y").within(prefix="plant", source="f")
        InvalidInputError('f: plant.B: expected x, found y')
        """
        key = f"{prefix}.{self.key}" if prefix and self.key else (prefix or self.key)
        return InvalidInputError(
            key, expected=self.expected, found=self.found, source=source or self.source
        )


def require_table(value, key: str) -> dict:
    """``value`` if it is a table (a dict) of a problem file's tree, else an error at ``key``.

    Examples
    --------
    >>> require_table([1, 2], "plant")
    Traceback (most recent call last):
        ...
    qigraph.errors.InvalidInputError: plant: expected a table, found list
    """
    if not isinstance(value, dict):
        raise InvalidInputError(key, expected="a table", found=type(value).__name__)
    return value


def require_keys(tree: Mapping, where: str, *, required: tuple, optional: tuple) -> None:
    """Check that the table ``tree`` at ``where`` has every ``required`` key and no key
    outside ``required`` and ``optional``.

    Examples
    --------
    >>> require_keys({"A": 1, "E": 2}, "plant", required=("A", "B"), optional=("C",))
    Traceback (most recent call last):
        ...
    qigraph.errors.InvalidInputError: plant.E: expected one of the keys A, B, C, found unknown key 'E'
    """
    prefix = f"{where}." if where else ""
    for key in tree:
        if key not in required and key not in optional:
            raise InvalidInputError(f"{prefix}{key}",
                                    expected="one of the keys " + ", ".join((*required, *optional)),
                                    found=f"unknown key {key!r}")
    for key in required:
        if key not in tree:
            raise InvalidInputError(f"{prefix}{key}", expected="a value", found="nothing (missing)")
