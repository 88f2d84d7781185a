"""The exceptions of :mod:`limb`: everything limb raises derives from :class:`LimbError`."""

from __future__ import annotations

from typing import List, Optional, Tuple


class LimbError(Exception):
    """An error of limb: a numerical failure, or (as a subclass) bad input.

    A Rust panic inside limb is caught at the boundary and raised as this class, so
    that no panic aborts the interpreter.
    """


class InvalidArgument(LimbError, ValueError):
    """A bad argument: the message names the argument and its allowed range.

    Also a :class:`ValueError`, so ``except ValueError`` catches it.
    """


class ModelFileError(LimbError):
    """A model file that cannot be read or is wrong.

    Attributes
    ----------
    path : str or None
        The file as given (None for an unknown shipped model's name).
    line : int or None
        1-based line of the first mistake (None when the file could not be read).
    column : int or None
        1-based column (in characters) of the first mistake.
    key : str or None
        The TOML key on that line, when the line is ``key = value``.
    errors : list of (int, int, str)
        Every mistake as (line, column, message), in the order found.
    message : str
        The CLI's message: every mistake as ``FILE:LINE:COL: message``.
    """

    def __init__(
        self,
        message: str,
        path: Optional[str] = None,
        line: Optional[int] = None,
        column: Optional[int] = None,
        key: Optional[str] = None,
        errors: Optional[List[Tuple[int, int, str]]] = None,
    ) -> None:
        super().__init__(message)
        self.message = message
        self.path = path
        self.line = line
        self.column = column
        self.key = key
        self.errors = list(errors or [])
