"""YAML -> typed values, with errors that name the file, the key and what was expected.

Every loader of wbqp reads its YAML through :func:`load_yaml`, which returns a :class:`Node`. A node knows the
file it came from and its dotted key path, so ``node.vector("center", 3)`` on a bad value raises
``ConfigError("scene.yaml", "obstacles[2].center", "a list of 3 finite numbers, got [1, 2]")``.

Every physical value is read with its ``quantity`` (a key of :data:`wbqp.ranges.RANGES`, the one table of sane
ranges): ``node.vector("center", 3, quantity="position")`` on ``[1e308, 0, 0.5]`` raises
``ConfigError("scene.yaml", "obstacles[2].center[0]", "expected a position coordinate [m] from -1000 to 1000
(wbqp's sane range), got 1e+308")``. A vector of mixed quantities takes one per entry
(``quantity=("speed", "speed", "angular_speed")``).
"""

from __future__ import annotations

import difflib
import math
import re
from collections.abc import Iterator, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from wbqp.errors import ConfigError
from wbqp.ranges import MAX_SAMPLES, RANGES

#: a quantity name (:data:`wbqp.ranges.RANGES`), one per entry of a vector, or None (no range check)
Quantity = str | tuple[str, ...] | None

_MISSING = object()


def closest(name: object, valid: Sequence[object]) -> str:
    """``" (did you mean 'X'?)"`` with the valid name closest to ``name`` (difflib), or ``""`` if none is close."""
    match = difflib.get_close_matches(str(name), [str(v) for v in valid], n=1, cutoff=0.6)
    return f" (did you mean '{match[0]}'?)" if match else ""


def sample_count(duration: float, dt: float, what: str, limit: int = MAX_SAMPLES) -> str | None:
    """None when ``duration / dt`` samples fit in ``limit``, else the reason (``what`` names the quantity)."""
    n = duration / dt
    if n + 1 > limit:
        return f"{what} = {duration:g} / {dt:g} = {n:.3g} samples, more than the limit of {limit}"
    return None


def load_yaml(path: str | Path, *, empty_hint: str = "") -> Node:
    """Read a YAML mapping from ``path``; raise :class:`ConfigError` if unreadable, empty (no YAML document, or only
    comments: a file cut to nothing reads the same; ``empty_hint`` says how to write an intended empty one) or not
    a mapping."""
    p = Path(path)
    if not p.exists():
        raise ConfigError(p, None, "file does not exist")
    if not p.is_file():
        raise ConfigError(p, None, "expected a file, got a directory or special file")
    try:
        text = p.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise ConfigError(p, None, f"cannot read the file as UTF-8 text ({exc})") from None
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark is not None else ""
        raise ConfigError(p, None, f"invalid YAML{where}: {getattr(exc, 'problem', exc)}") from None
    if data is None:
        raise ConfigError(p, None, "the file is empty (no YAML document): expected a YAML mapping"
                          + (f"; {empty_hint}" if empty_hint else ""))
    if not isinstance(data, dict):
        raise ConfigError(p, None, f"expected a YAML mapping at the top level, got {type(data).__name__}")
    return Node(data, p, "")


def _join(prefix: str, key: str | int) -> str:
    if isinstance(key, int):
        return f"{prefix}[{key}]"
    return f"{prefix}.{key}" if prefix else str(key)


class Node:
    """A mapping read from a YAML file, with typed accessors that raise :class:`ConfigError`."""

    def __init__(self, data: dict, file: Path | str | None, path: str = ""):
        self.data = data
        self.file = Path(file) if file is not None else None
        self.path = path

    # -- generic -----------------------------------------------------------------------------------------
    def error(self, key: str | int | None, expected: str) -> ConfigError:
        """A :class:`ConfigError` for ``key`` of this node (or the node itself when ``key`` is None)."""
        return ConfigError(self.file, _join(self.path, key) if key is not None else (self.path or None), expected)

    def __contains__(self, key: str) -> bool:
        return key in self.data

    def keys(self) -> list[str]:
        return list(self.data.keys())

    def __iter__(self) -> Iterator[str]:
        return iter(list(self.data.keys()))

    def raw(self, key: str, default: Any = _MISSING) -> Any:
        """The raw value of ``key``; without a default a missing key is an error."""
        if key not in self.data or self.data[key] is None:
            if default is _MISSING:
                typo = difflib.get_close_matches(key, [str(k) for k in self.data if k != key], n=1, cutoff=0.6)
                raise self.error(key, "missing required key" + (f" (found '{typo[0]}': a typo?)" if typo else ""))
            return default
        return self.data[key]

    def check_keys(self, allowed: Sequence[str]) -> None:
        """Reject unknown keys (catches typos such as ``raduis``)."""
        unknown = [k for k in self.data if k not in allowed]
        if unknown:
            raise self.error(str(unknown[0]),
                             f"unknown key{closest(unknown[0], allowed)}; expected one of {sorted(allowed)}")

    # -- nested ------------------------------------------------------------------------------------------
    def child(self, key: str, default: Any = _MISSING) -> Node:
        value = self.raw(key, default)
        if value is default and default is not _MISSING:
            return Node(dict(value or {}), self.file, _join(self.path, key))
        if not isinstance(value, dict):
            raise self.error(key, f"expected a mapping, got {type(value).__name__}")
        return Node(value, self.file, _join(self.path, key))

    def children(self, key: str, default: Any = _MISSING) -> list[Node]:
        """A list of mappings (e.g. ``obstacles``)."""
        value = self.raw(key, default)
        if not isinstance(value, list):
            raise self.error(key, f"expected a list of mappings, got {type(value).__name__}")
        out = []
        for i, item in enumerate(value):
            if not isinstance(item, dict):
                raise ConfigError(self.file, _join(_join(self.path, key), i),
                                  f"expected a mapping, got {type(item).__name__}")
            out.append(Node(item, self.file, _join(_join(self.path, key), i)))
        return out

    def items(self) -> Iterator[tuple[str, Any]]:
        return iter(self.data.items())

    # -- scalars -----------------------------------------------------------------------------------------
    def number(self, key: str, default: Any = _MISSING, *, min: float | None = None, max: float | None = None,
               strict_min: bool = False, quantity: str | None = None) -> float:
        """A finite number within ``min`` / ``max`` (the key's own bounds, checked first) and within the sane range
        of ``quantity`` (module doc)."""
        value = self.raw(key, default)
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
            raise self.error(key, f"expected a finite number, got {value!r}{_text_number(value)}")
        value = float(value)
        if min is not None and (value < min or (strict_min and value <= min)):
            raise self.error(key, f"expected a number {'>' if strict_min else '>='} {min}, got {value}")
        if max is not None and value > max:
            raise self.error(key, f"expected a number <= {max}, got {value}")
        if quantity is not None and (why := RANGES[quantity].violation(value)):
            raise self.error(key, why)
        return value

    def integer(self, key: str, default: Any = _MISSING, *, min: int | None = None, max: int | None = None) -> int:
        value = self.raw(key, default)
        if isinstance(value, bool) or not isinstance(value, int):
            raise self.error(key, f"expected an integer, got {value!r}")
        if min is not None and value < min:
            raise self.error(key, f"expected an integer >= {min}, got {value}")
        if max is not None and value > max:
            raise self.error(key, f"expected an integer <= {max} (the limit), got {value}")
        return int(value)

    def string(self, key: str, default: Any = _MISSING, *, choices: Sequence[str] | None = None) -> str:
        value = self.raw(key, default)
        if not isinstance(value, str):
            raise self.error(key, f"expected a string, got {value!r}")
        if choices is not None and value not in choices:
            raise self.error(key, f"expected one of {list(choices)}, got {value!r}")
        return value

    def boolean(self, key: str, default: Any = _MISSING) -> bool:
        value = self.raw(key, default)
        if not isinstance(value, bool):
            raise self.error(key, f"expected true or false, got {value!r}")
        return value

    def strings(self, key: str, default: Any = _MISSING) -> list[str]:
        value = self.raw(key, default)
        if not isinstance(value, list) or not all(isinstance(v, str) for v in value):
            raise self.error(key, f"expected a list of strings, got {value!r}")
        return list(value)

    def path_value(self, key: str, default: Any = _MISSING) -> Path:
        """A path, relative to the YAML file's folder unless absolute."""
        value = self.string(key, default) if key in self.data or default is _MISSING else default
        if value is None:
            return None  # type: ignore[return-value]
        p = Path(value)
        if not p.is_absolute() and self.file is not None:
            p = self.file.parent / p
        return p

    # -- arrays ------------------------------------------------------------------------------------------
    def vector(self, key: str, n: int | None = None, default: Any = _MISSING, *,
               quantity: Quantity = None) -> np.ndarray:
        """A finite float vector of length ``n`` (any if None), each entry within the sane range of its quantity."""
        value = self.raw(key, default)
        return as_vector(value, n, self.file, _join(self.path, key), quantity)

    def matrix(self, key: str, shape: tuple[int | None, int | None], default: Any = _MISSING, *,
               quantity: Quantity = None) -> np.ndarray:
        """A finite float matrix of ``shape``; ``quantity``: of every entry, or one per column."""
        value = self.raw(key, default)
        return as_matrix(value, shape, self.file, _join(self.path, key), quantity)

    def check_range(self, key: str, arr: np.ndarray, quantity: Quantity) -> None:
        """:func:`check_range` of the values ``arr`` read from ``key`` (after checks of the key's own)."""
        check_range(arr, quantity, self.file, _join(self.path, key))

    def weight(self, key: str, n: int, *, definite: bool) -> np.ndarray:
        """An n x n weight: a list of n numbers (the diagonal) or n lists of n numbers (a full matrix). It must be
        symmetric positive semidefinite, or positive definite with ``definite`` (a weight that is inverted)."""
        value = self.raw(key)
        if isinstance(value, list) and value and all(isinstance(v, list) for v in value):
            W = self.matrix(key, (n, n))
            check_range(np.abs(W), "weight", self.file, _join(self.path, key))
            if not np.allclose(W, W.T, rtol=1e-9, atol=1e-12):
                raise self.error(key, "expected a symmetric matrix, got an asymmetric one")
        else:
            W = np.diag(self.vector(key, n))
            check_range(np.abs(np.diag(W)), "weight", self.file, _join(self.path, key))
        low = float(np.linalg.eigvalsh(W).min())
        if low < 0 or (definite and low <= 0):
            kind = "positive definite (every weight > 0)" if definite else "positive semidefinite (weights >= 0)"
            raise self.error(key, f"expected a {kind} weight, got smallest eigenvalue {low:.3g}")
        return W


def check_range(arr: np.ndarray, quantity: Quantity, file: Path | str | None, key: str) -> None:
    """ConfigError naming the first entry of ``arr`` (a vector, or a matrix whose rows are named) outside the sane
    range of its quantity (``quantity``: one for all entries, or one per entry of a vector / column of a matrix)."""
    if quantity is None:
        return
    rows = arr.reshape(1, -1) if arr.ndim == 1 else arr.reshape(arr.shape[0], -1)
    names = (quantity,) * rows.shape[1] if isinstance(quantity, str) else quantity
    for i, row in enumerate(rows):
        for j, (v, q) in enumerate(zip(row, names)):
            why = RANGES[q].violation(float(v))
            if why:
                where = f"{key}[{j}]" if arr.ndim == 1 else f"{key}[{i}]"
                raise ConfigError(file, where, why if arr.ndim == 1 else f"entry {j}: {why}")


def as_vector(value: Any, n: int | None, file: Path | str | None, key: str, quantity: Quantity = None
              ) -> np.ndarray:
    """Convert ``value`` to a finite float vector of length ``n`` (any length if None), each entry within the sane
    range of its ``quantity`` (:func:`check_range`), or raise ConfigError."""
    what = f"a list of {n} finite numbers" if n is not None else "a list of finite numbers"
    if isinstance(value, (int, float)) and not isinstance(value, bool) and n == 1:
        value = [value]
    if not isinstance(value, (list, tuple, np.ndarray)):
        raise ConfigError(file, key, f"expected {what}, got {value!r}")
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise ConfigError(file, key, f"expected {what}, got {value!r}") from None
    if arr.ndim != 1 or (n is not None and arr.shape[0] != n):
        raise ConfigError(file, key, f"expected {what}, got {_short(value)} (length {len(value)})")
    if not np.all(np.isfinite(arr)):
        raise ConfigError(file, key, f"expected {what}, got a NaN or infinite entry in {_short(value)}")
    check_range(arr, quantity, file, key)
    return arr


def as_matrix(value: Any, shape: tuple[int | None, int | None], file: Path | str | None, key: str,
              quantity: Quantity = None) -> np.ndarray:
    """Convert ``value`` to a finite float matrix of ``shape`` (None = any), every entry (or each column) within
    the sane range of ``quantity`` (:func:`check_range`, the row named), or raise ConfigError."""
    r, c = shape
    what = f"a {r if r is not None else 'n'} x {c if c is not None else 'm'} matrix (list of rows) of finite numbers"
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise ConfigError(file, key, f"expected {what}, got {_short(value)}") from None
    if arr.ndim != 2 or (r is not None and arr.shape[0] != r) or (c is not None and arr.shape[1] != c):
        raise ConfigError(file, key, f"expected {what}, got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ConfigError(file, key, f"expected {what}, got a NaN or infinite entry")
    check_range(arr, quantity, file, key)
    return arr


def _text_number(value: Any) -> str:
    """A hint for a number YAML 1.1 reads as text (``1e9``, ``1.0e9``: an exponent needs a dot and a sign)."""
    if isinstance(value, str) and re.fullmatch(r"[-+]?(\d+\.?\d*|\.\d+)[eE][-+]?\d+", value.strip()):
        return f" (YAML reads {value} as text: write an exponent as 1.0e+9 or 1.0e-9)"
    return ""


def _short(value: Any, limit: int = 60) -> str:
    text = repr(value)
    return text if len(text) <= limit else text[: limit - 3] + "..."
