"""Safe outputs and YAML config errors (file, key, expectation)."""

from __future__ import annotations

import os

import numpy as np
import pytest

from wbqp.config import as_matrix, load_yaml
from wbqp.errors import ConfigError, InputError
from wbqp.io import atomic_path, write_text_atomic


def test_failed_write_keeps_the_existing_file(tmp_path):
    target = tmp_path / "out.txt"
    target.write_text("old")
    with pytest.raises(RuntimeError), atomic_path(target) as tmp:
        tmp.write_text("half")
        raise RuntimeError("writer died")
    assert target.read_text() == "old"
    assert [p.name for p in tmp_path.iterdir()] == ["out.txt"]  # no temporary left behind


def test_successful_write_replaces_with_normal_permissions(tmp_path):
    target = tmp_path / "sub" / "out.txt"
    write_text_atomic(target, "new")
    assert target.read_text() == "new"
    umask = os.umask(0)
    os.umask(umask)
    assert (target.stat().st_mode & 0o777) == (0o666 & ~umask)


def test_yaml_errors_name_file_and_key(tmp_path):
    p = tmp_path / "c.yaml"
    p.write_text("a: {b: [1, 2]}\nitems:\n  - {x: 1}\n  - {x: nope}\n")
    node = load_yaml(p)
    with pytest.raises(ConfigError, match=r"c.yaml: key 'a.b': expected a list of 3 finite numbers"):
        node.child("a").vector("b", 3)
    with pytest.raises(ConfigError, match=r"key 'items\[1\].x': expected a finite number"):
        [n.number("x") for n in node.children("items")]
    with pytest.raises(ConfigError, match="missing required key"):
        node.number("zzz")
    p.write_text("a: [1, 2\n")
    with pytest.raises(ConfigError, match="invalid YAML at line"):
        load_yaml(p)
    p.write_text("- 1\n- 2\n")
    with pytest.raises(ConfigError, match="mapping at the top level"):
        load_yaml(p)
    with pytest.raises(ConfigError, match="does not exist"):
        load_yaml(tmp_path / "none.yaml")


def test_matrix_shape_and_nan():
    assert as_matrix(np.eye(3).tolist(), (3, 3), "k.yaml", "K").shape == (3, 3)
    with pytest.raises(ConfigError, match="3 x 3"):
        as_matrix([[1, 2], [3, 4]], (3, 3), "k.yaml", "K")
    with pytest.raises(ConfigError, match="NaN"):
        as_matrix([[1, float("nan")], [3, 4]], (2, 2), "k.yaml", "K")


def test_output_path_that_is_a_directory_or_unwritable_is_a_clear_error(tmp_path):
    with pytest.raises(InputError, match="existing directory"), atomic_path(tmp_path) as tmp:
        tmp.write_text("never")
    blocker = tmp_path / "file"
    blocker.write_text("old")
    with pytest.raises(InputError, match="cannot write"):
        write_text_atomic(blocker / "out.txt", "new")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["file"] and blocker.read_text() == "old"


def test_check_output_creates_nothing_and_names_the_flag(tmp_path):
    """Issue 26 item 12: the check every command makes before its work (wbqp.cli.check_outputs)."""
    from wbqp.io import check_output

    check_output(tmp_path / "new" / "deeper" / "out.npz", "-o")  # missing folders: created later by the writer
    check_output(tmp_path / "new" / "dir", "--out", "folder")
    assert sorted(p.name for p in tmp_path.iterdir()) == []
    (tmp_path / "afile").write_text("x")
    (tmp_path / "adir").mkdir()
    cases = [(tmp_path / "adir", "file", "-o", "expected an output file, got an existing directory"),
             (tmp_path / "afile", "folder", "--out", "expected an output folder, got an existing file"),
             (tmp_path / "afile" / "x.yaml", "file", "-o", "afile is a file, not a folder"),
             (tmp_path / "afile" / "frames", "video", "-o", "cannot write the output folder here"),
             (tmp_path / "afile", "video", "-o", "expected an output folder, got an existing file")]
    for path, kind, flag, words in cases:
        with pytest.raises(InputError) as info:
            check_output(path, flag, kind)
        assert str(info.value).startswith(f"{flag} {path}: ") and words in str(info.value), str(info.value)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["adir", "afile"]
