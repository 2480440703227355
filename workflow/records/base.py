# SPDX-License-Identifier: GPL-2.0-or-later
"""What every run-file record shares: reading a JSON object with one-line errors, checking each
field against its declared type, and writing the fields back in their declared order.

A record checks, it does not convert: the values it reads are the values it writes, so
``Record.from_json(p).to_json()`` is the file's content (``tests/workflow/test_records.py``).  A
field with a default is one that older files lack; a file without it reads as the default and
writes without it again (``absent``).
"""
from __future__ import annotations

import json
import math
import types
import typing
from dataclasses import MISSING, dataclass, field, fields
from functools import cache
from pathlib import Path

from workflow.errors import UserError


def read_json(path: Path, what: str) -> dict:
    """A JSON object from ``path``; UserError naming the file when it is missing or invalid
    (``what`` says what the file is and which stage writes it)."""
    path = Path(path)
    if not path.exists():
        raise UserError(f"{path}: missing ({what}); run the earlier pipeline stage first")
    if path.is_dir():
        raise UserError(f"{path}: is a directory, not a JSON file ({what})")
    try:
        data = json.loads(path.read_text())
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise UserError(f"{path}: not valid JSON ({exc})") from None
    if not isinstance(data, dict):
        raise UserError(f"{path}: expected a JSON object ({what}), got a {type(data).__name__}")
    return data


def _is_number(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


_CHECKS = {float: _is_number, int: lambda v: isinstance(v, int) and not isinstance(v, bool),
           bool: lambda v: isinstance(v, bool), str: lambda v: isinstance(v, str),
           list: lambda v: isinstance(v, list), dict: lambda v: isinstance(v, dict),
           typing.Any: lambda v: True}
_NAMES = {float: "a number", int: "an integer", bool: "true or false", str: "a string", list: "a list",
          dict: "an object"}


def _options(hint) -> tuple:
    """The types a field accepts: (float, NoneType) for ``float | None``."""
    if isinstance(hint, types.UnionType) or typing.get_origin(hint) is typing.Union:
        return tuple(typing.get_args(hint))
    return (hint,)


def _base(t):
    return typing.get_origin(t) or t


@dataclass(frozen=True, kw_only=True)
class Record:
    """A typed run file (subclasses declare the fields, in the order the writer writes them)."""

    #: the fields with defaults that the file did not have (not written back)
    absent: frozenset = field(default=frozenset(), repr=False, compare=False)
    #: the file it was read from (None: made by its writer), named in errors
    path: Path | None = field(default=None, repr=False, compare=False)

    #: what the file is and which command writes it (for "missing" errors); set by subclasses
    WHAT: typing.ClassVar[str] = "run file"
    #: fields a writer writes only when they hold something (not null)
    WRITTEN_WHEN_SET: typing.ClassVar[tuple] = ()

    @classmethod
    @cache
    def _hints(cls) -> dict:
        return typing.get_type_hints(cls)

    @classmethod
    def from_json(cls, path: Path):
        """The record of the file ``path``; UserError naming the file and the field."""
        return cls.from_dict(read_json(path, cls.WHAT), path)

    @classmethod
    def from_dict(cls, d: dict, path: Path):
        """The record of ``d``, the content of ``path`` (named in errors)."""
        hints, vals, absent = cls._hints(), {}, []
        for f in fields(cls):
            if f.name in _OWN:
                continue
            if f.name not in d:
                if f.default is MISSING and f.default_factory is MISSING:
                    raise UserError(f"{path}: missing field {f.name!r}")
                absent.append(f.name)
                continue
            vals[f.name] = _check(d[f.name], hints[f.name], path, f.name)
        cls.validate(vals, path)
        return cls(**vals, absent=frozenset(absent), path=Path(str(path)))

    @classmethod
    def validate(cls, vals: dict, path: Path) -> None:
        """Checks beyond the types (subclasses: ranges); raise UserError naming ``path``."""

    def require(self, *names: str):
        """The values of ``names`` (one value for one name); UserError naming the file when one
        is absent or null (the fields with defaults that a reader needs)."""
        for n in names:
            if getattr(self, n) is None:
                if n in self.absent or self.path is None:
                    raise UserError(f"{self.path}: missing field {n!r}")
                want = _wanted(t for t in _options(self._hints()[n]) if t is not type(None))
                raise UserError(f"{self.path}: field {n!r} must be {want}, got None")
        vals = tuple(getattr(self, n) for n in names)
        return vals[0] if len(vals) == 1 else vals

    def to_json(self) -> dict:
        """The file's content: the fields in order, nested records as objects, less ``absent``
        and the WRITTEN_WHEN_SET fields that are None."""
        return {f.name: _plain(getattr(self, f.name)) for f in fields(self)
                if f.name not in _OWN and f.name not in self.absent
                and not (f.name in self.WRITTEN_WHEN_SET and getattr(self, f.name) is None)}


_OWN = ("absent", "path")     # Record's own fields, not the file's


def _check(v, hint, path: Path, name: str):
    opts = _options(hint)
    if v is None and type(None) in opts:
        return None
    for t in opts:                  # dict[str, SomeRecord]: an object of records
        args = typing.get_args(t)
        if _base(t) is dict and len(args) == 2 and isinstance(args[1], type) and issubclass(args[1], Record):
            if not isinstance(v, dict):
                raise UserError(f"{path}: field {name!r} must be an object, got {v!r}"[:300])
            return {k: args[1].from_dict(e, f"{path}: field {name!r}[{k!r}]") if isinstance(e, dict) else
                    _check(e, args[1], path, f"{name}[{k!r}]") for k, e in v.items()}
    for t in opts:
        if isinstance(t, type) and issubclass(t, Record):
            if isinstance(v, dict):
                return t.from_dict(v, f"{path}: field {name!r}")
            continue
        check = _CHECKS.get(_base(t))
        if check is not None and check(v):
            if _base(t) is float and not math.isfinite(v):
                raise UserError(f"{path}: field {name!r} is not finite")
            return v
    raise UserError(f"{path}: field {name!r} must be {_wanted(opts)}, got {v!r}"[:300])


def _wanted(types) -> str:
    """'a number or null': what a field of these types holds, for an error message."""
    return " or ".join(_NAMES.get(_base(t), "null" if t is type(None) else getattr(t, "__name__", str(t)))
                       for t in types)


def _plain(v):
    if isinstance(v, Record):
        return v.to_json()
    if isinstance(v, dict) and any(isinstance(e, Record) for e in v.values()):
        return {k: _plain(e) for k, e in v.items()}
    return v
