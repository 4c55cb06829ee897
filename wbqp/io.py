"""Safe file output: nothing is half-written, and a failed run never replaces an existing file."""

from __future__ import annotations

import contextlib
import json
import os
import tempfile
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import yaml

from wbqp.errors import InputError


@contextlib.contextmanager
def atomic_path(path: str | Path, suffix: str | None = None) -> Iterator[Path]:
    """Yield a temporary path beside ``path``; on success it replaces ``path`` atomically, on error it is removed.

    Missing parent folders are created. An output path that is a directory, or a folder that cannot be written,
    is an :class:`~wbqp.errors.InputError` raised before anything is written.

    Use it for any writer that wants a file name (``np.savez``, ``cv2.VideoWriter``, ``fig.savefig``)::

        with atomic_path("run.npz") as tmp:
            np.savez(tmp, ...)
    """
    target = Path(path)
    if target.is_dir():
        raise InputError(f"{target}: expected an output file, got an existing directory")
    sfx = suffix if suffix is not None else "".join(target.suffixes)
    try:
        target.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp_name = tempfile.mkstemp(prefix=f".{target.name}.", suffix=f".tmp{sfx}", dir=target.parent)
    except OSError as exc:
        raise InputError(f"{target}: cannot write the output file here ({exc.strerror or exc})") from exc
    os.close(fd)
    tmp = Path(tmp_name)
    umask = os.umask(0)
    os.umask(umask)
    try:
        yield tmp
        if tmp.exists():
            os.chmod(tmp, 0o666 & ~umask)  # mkstemp makes 0600; give the file the usual permissions
        os.replace(tmp, target)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            tmp.unlink()
        raise


def output_folder(path: str | Path, what: str = "--out") -> Path:
    """Create the output folder ``path`` (and its parents) and check that files can be written in it; InputError
    naming ``what`` when it is a file, under a file, or not writable. Returns it as a Path."""
    folder = Path(path)
    if folder.exists() and not folder.is_dir():
        raise InputError(f"{what} {folder}: expected an output folder, got an existing file")
    try:
        folder.mkdir(parents=True, exist_ok=True)
        fd, probe = tempfile.mkstemp(prefix=".write_check.", dir=folder)
    except OSError as exc:
        raise InputError(f"{what} {folder}: cannot write the output folder here ({exc.strerror or exc})") from None
    os.close(fd)
    os.unlink(probe)
    return folder


def write_text_atomic(path: str | Path, text: str) -> None:
    """Write ``text`` to ``path`` atomically (UTF-8)."""
    with atomic_path(path) as tmp:
        tmp.write_text(text, encoding="utf-8")


def write_yaml_atomic(path: str | Path, data: Any) -> None:
    """Dump ``data`` as YAML to ``path`` atomically (block style, keys in insertion order)."""
    write_text_atomic(path, yaml.safe_dump(data, sort_keys=False, default_flow_style=None, width=120))


def write_json_atomic(path: str | Path, data: Any) -> None:
    """Dump ``data`` as JSON to ``path`` atomically."""
    write_text_atomic(path, json.dumps(data, indent=2) + "\n")
