"""Safe file output (nothing is half-written, and a failed run never replaces an existing file), the writer of the
run files' ``.npz`` (:func:`write_npz`) and the one reader of wbqp's ``.npz`` files (:func:`read_npz`: a damaged,
truncated or foreign file is one clear error)."""

from __future__ import annotations

import contextlib
import json
import os
import re
import tempfile
import zipfile
import zlib
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from wbqp.errors import ConfigError, InputError

#: the first bytes of a zip archive (an ``.npz`` file is one)
_ZIP_MAGIC = b"PK\x03\x04"


#: zlib level of :func:`write_npz`: level 1 packs wbqp's run files (float arrays, little redundancy) as small as
#: numpy's default (6) does, within 1 %, in three quarters of the time
NPZ_COMPRESSLEVEL = 1


def write_npz(fh: Any, arrays: dict[str, np.ndarray]) -> None:
    """``numpy.savez_compressed`` into the open binary file ``fh`` at zlib level :data:`NPZ_COMPRESSLEVEL` (the
    same archive layout: one ``<key>.npy`` member per array, no pickles)."""
    with zipfile.ZipFile(fh, mode="w", compression=zipfile.ZIP_DEFLATED, compresslevel=NPZ_COMPRESSLEVEL,
                         allowZip64=True) as zf:
        for key, value in arrays.items():
            with zf.open(f"{key}.npy", "w", force_zip64=True) as member:
                np.lib.format.write_array(member, np.asanyarray(value), allow_pickle=False)


def read_npz(path: str | Path, what: str) -> dict[str, np.ndarray]:
    """Every array of the ``.npz`` file ``path`` (no pickles), read at once. ``what`` names the kind of file in the
    errors ("a run file written by wbqp run"): a :class:`~wbqp.errors.ConfigError` naming the file (and the array)
    for a missing file, a folder, a file that is not a zip archive, one cut short (a zip without its end record),
    one whose compressed data or checksum is damaged, or one that holds Python objects (wbqp never writes any)."""
    p = Path(path)
    if not p.exists():
        raise ConfigError(p, None, "file does not exist")
    if not p.is_file():
        raise ConfigError(p, None, f"expected {what} (.npz), cannot read it: a directory or special file")
    try:
        with open(p, "rb") as fh:
            head = fh.read(4)
        is_zip = zipfile.is_zipfile(p)
    except OSError as exc:
        raise ConfigError(p, None, f"expected {what} (.npz), cannot read it ({exc.strerror or exc})") from None
    if not is_zip:
        if head == _ZIP_MAGIC:
            raise ConfigError(p, None, f"expected {what} (.npz), cannot read it: the file is truncated (a zip "
                                       f"archive without its end record: cut short while copying or writing?)")
        why = "the file is empty" if not head else "not an .npz (zip) archive"
        raise ConfigError(p, None, f"expected {what} (.npz), cannot read it: {why}")
    key = None
    try:
        with np.load(p, allow_pickle=False) as npz:
            data = {}
            for key in npz.files:
                data[key] = npz[key]
    except (zipfile.BadZipFile, zlib.error, EOFError, OSError) as exc:
        raise ConfigError(p, key, f"expected {what} (.npz), cannot read it: the file is damaged ({exc})") from None
    except ValueError as exc:
        why = ("it holds Python objects (pickles), which wbqp never writes" if "pickle" in str(exc)
               else f"an array cannot be read ({exc})")
        raise ConfigError(p, key, f"expected {what} (.npz), cannot read it: {why}") from None
    return data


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
    check_output(target, None, "file")
    sfx = suffix if suffix is not None else "".join(target.suffixes)
    try:
        target.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp_name = tempfile.mkstemp(prefix=f".{target.name}.", suffix=f".tmp{sfx}", dir=target.parent)
    except OSError as exc:
        raise InputError(f"{target}: cannot write the output file here ({exc.strerror or exc})") from exc
    os.close(fd)
    return Path(tmp_name)


#: what :func:`check_output` accepts: an output file, an output folder, or a video (a file, or a folder of frames
#: when the name has no suffix: ``wbqp synth-demo -o``)
OUTPUT_KINDS = ("file", "folder", "video")


def check_output(path: str | Path, flag: str | None, kind: str = "file") -> None:
    """Check, before any work, that the output ``path`` of ``flag`` (a command-line option, None for an API call)
    can be written: a file must not be an existing directory and a folder not an existing file, and the nearest
    existing folder on its way must be a folder in which a file can be created (probed with a temporary file,
    removed at once; missing folders are created later, by the writer). An :class:`~wbqp.errors.InputError`
    naming the flag and the path otherwise. Creates nothing."""
    target = Path(path)
    where = f"{flag} {target}" if flag else str(target)
    folder = kind == "folder" or (kind == "video" and target.suffix == "")
    if folder and target.exists() and not target.is_dir():
        raise InputError(f"{where}: expected an output folder, got an existing file")
    if not folder and target.is_dir():
        raise InputError(f"{where}: expected an output file, got an existing directory")
    ancestor = target if folder and target.is_dir() else target.parent
    while not ancestor.exists() and ancestor != ancestor.parent:
        ancestor = ancestor.parent
    if not ancestor.is_dir():
        raise InputError(f"{where}: cannot write the output {'folder' if folder else 'file'} here "
                         f"({ancestor} is a file, not a folder)")
    try:
        fd, probe = tempfile.mkstemp(prefix=".write_check.", dir=ancestor)
    except OSError as exc:
        raise InputError(f"{where}: cannot write the output {'folder' if folder else 'file'} here "
                         f"({exc.strerror or exc}: {ancestor})") from None
    os.close(fd)
    os.unlink(probe)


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
    """Create the output folder ``path`` (and its parents) after :func:`check_output` (InputError naming ``what``
    when it is a file, under a file, or not writable). Returns it as a Path."""
    folder = Path(path)
    check_output(folder, what, "folder")
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise InputError(f"{what} {folder}: cannot write the output folder here ({exc.strerror or exc})") from None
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
