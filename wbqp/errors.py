"""Exceptions of wbqp. Every error a user can cause is a :class:`WbqpError` with a readable message."""

from __future__ import annotations


class WbqpError(Exception):
    """Base class of every error wbqp raises on purpose (the CLI prints it in one line, exit status 2)."""


class ConfigError(WbqpError):
    """A configuration or data file is wrong: names the file, the key and what was expected."""

    def __init__(self, file: object, key: str | None, expected: str):
        self.file = str(file) if file is not None else "<input>"
        self.key = key
        self.expected = expected
        where = f"{self.file}" + (f": key '{key}'" if key else "")
        super().__init__(f"{where}: {expected}")


class ModelError(WbqpError):
    """A robot model cannot be built (URDF missing, frame or joint unknown)."""


class InputError(WbqpError):
    """A value passed to the API or the CLI is invalid (wrong length, NaN, out of range)."""
