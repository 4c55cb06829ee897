"""Safe file output: nothing is half-written, and a failed run never replaces an existing file."""

from __future__ import annotations

import contextlib
import json
import os
import re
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
    tmp = _temp_beside(target, suffix)
    try:
        yield tmp
        _replace(tmp, target)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            tmp.unlink()
        raise


#: the name :func:`atomic_path` gives a temporary file: ``.<target name>.<8 random characters>.tmp<suffix>``
_TEMP_NAME = re.compile(r"^\..+\.[a-z0-9_]{8}\.tmp(\.[^.]+)*$")


def _temp_beside(target: Path, suffix: str | None) -> Path:
    """An empty temporary file beside ``target`` (named as :data:`_TEMP_NAME`); the parent folder is created."""
    if target.is_dir():
        raise InputError(f"{target}: expected an output file, got an existing directory")
    sfx = suffix if suffix is not None else "".join(target.suffixes)
    try:
        target.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp_name = tempfile.mkstemp(prefix=f".{target.name}.", suffix=f".tmp{sfx}", dir=target.parent)
    except OSError as exc:
        raise InputError(f"{target}: cannot write the output file here ({exc.strerror or exc})") from exc
    os.close(fd)
    return Path(tmp_name)


def _replace(tmp: Path, target: Path) -> None:
    umask = os.umask(0)
    os.umask(umask)
    if tmp.exists():
        os.chmod(tmp, 0o666 & ~umask)  # mkstemp makes 0600; give the file the usual permissions
    os.replace(tmp, target)


def remove_stale_temps(folder: str | Path) -> list[str]:
    """Remove the temporary files that writes killed before their end (SIGKILL, power loss) left in ``folder``;
    a resumed command calls this before it writes. Returns the removed names (sorted)."""
    removed = []
    with contextlib.suppress(FileNotFoundError, NotADirectoryError):
        for entry in sorted(Path(folder).iterdir()):
            if entry.is_file() and _TEMP_NAME.match(entry.name):
                with contextlib.suppress(FileNotFoundError):
                    entry.unlink()
                    removed.append(entry.name)
    return removed


class StagedOutputs:
    """Output files of one command that replace their targets only when every one of them is complete.

    ``path(name)`` gives a temporary file beside ``folder/name`` to write; ``commit()`` then replaces every target
    (one ``os.replace`` each, after all the writing is done); leaving the ``with`` block by an exception, or without
    ``commit()``, removes the temporary files and leaves every existing target as it was::

        with StagedOutputs(out_dir) as out:
            out.write_text("summary.csv", text)
            fig.savefig(out.path("errors.png"))
            out.commit()
    """

    def __init__(self, folder: str | Path):
        self.folder = Path(folder)
        self._staged: dict[str, Path] = {}

    def path(self, name: str) -> Path:
        """The temporary file that will become ``folder/name``."""
        if name not in self._staged:
            self._staged[name] = _temp_beside(self.folder / name, None)
        return self._staged[name]

    def write_text(self, name: str, text: str) -> None:
        """Stage ``text`` (UTF-8) as ``folder/name``."""
        self.path(name).write_text(text, encoding="utf-8")

    def commit(self) -> None:
        """Replace every target by its staged file."""
        for name, tmp in list(self._staged.items()):
            _replace(tmp, self.folder / name)
            del self._staged[name]

    def __enter__(self) -> StagedOutputs:  # noqa: PYI034 - py310 has no typing.Self
        return self

    def __exit__(self, *exc: object) -> None:
        for tmp in self._staged.values():
            with contextlib.suppress(FileNotFoundError):
                tmp.unlink()
        self._staged.clear()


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
