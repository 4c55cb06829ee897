"""Primitive files and the library: bit-identical round trip, clear errors on bad files, atomic saving."""

import numpy as np
import pytest
import yaml

from wbqp.dmp import DiscreteDMP, Library, PoseDMP, load_primitive, save_primitive
from wbqp.dmp.quaternion import quat_exp
from wbqp.errors import ConfigError, WbqpError

S = np.linspace(0.0, 1.0, 80)
MJ = 10 * S**3 - 15 * S**4 + 6 * S**5
DEMO = np.stack((0.4 + 0.2 * MJ + 0.05 * np.sin(np.pi * MJ), -0.1 + 0.3 * MJ, np.full_like(S, 0.2)), axis=1)


def fitted(**kwargs):
    kwargs.setdefault("name", "reach")
    return DiscreteDMP(n_bfs=40, dt=0.01, dof_names=["x", "y", "z"], **kwargs).fit(DEMO, dt=0.01)


@pytest.mark.parametrize("kwargs", [{}, {"formulation": "robust"}, {"integrator": "exact", "goal_alpha": 5.0}])
def test_round_trip_is_bit_identical(tmp_path, kwargs):
    dmp = fitted(labels=["pick", "reach"], source="demos/reach.yaml", **kwargs)
    path = tmp_path / "reach.yaml"
    save_primitive(path, dmp)
    back = load_primitive(path)
    np.testing.assert_array_equal(back.weights, dmp.weights)
    for a, b in zip(dmp.rollout(goal=[0.7, 0.3, 0.25], tau=1.5), back.rollout(goal=[0.7, 0.3, 0.25], tau=1.5),
                    strict=True):
        np.testing.assert_array_equal(a, b)
    assert (back.name, back.labels, back.source, back.dof_names) == ("reach", ["pick", "reach"],
                                                                     "demos/reach.yaml", ["x", "y", "z"])
    save_primitive(tmp_path / "again.yaml", back)
    assert (tmp_path / "again.yaml").read_bytes() == path.read_bytes()


def test_pose_round_trip(tmp_path):
    q = quat_exp(np.stack((0.5 * MJ, -0.2 * MJ, 0.1 * MJ), axis=1))
    dmp = PoseDMP(n_bfs=30, dt=0.01, name="pose").fit(DEMO, q, dt=0.01)
    save_primitive(tmp_path / "pose.yaml", dmp)
    back = load_primitive(tmp_path / "pose.yaml")
    assert isinstance(back, PoseDMP)
    for a, b in zip(dmp.rollout(), back.rollout(), strict=True):
        np.testing.assert_array_equal(a, b)


def test_library_indexes_by_name_and_label(tmp_path):
    lib = Library(tmp_path / "lib")
    assert lib.names() == []
    lib.add(fitted(name="reach", labels=["pick"]))
    lib.add(fitted(name="place", labels=["pick", "place"], formulation="robust"))
    lib.add(fitted(name="wave"))
    again = Library(tmp_path / "lib")
    assert again.names() == ["place", "reach", "wave"]
    assert again.with_label("pick") == ["place", "reach"]
    assert again.labels() == {"pick": ["place", "reach"], "place": ["place"]}
    assert again.get("place").formulation == "robust"
    with pytest.raises(WbqpError, match="no primitive named"):
        again.get("nope")
    with pytest.raises(WbqpError, match="name"):
        lib.add(fitted(name="../evil"))
    save_primitive(tmp_path / "lib" / "copy.yaml", fitted(name="wave"))
    with pytest.raises(ConfigError, match="unique name"):
        Library(tmp_path / "lib")


def _saved_text(tmp_path):
    path = tmp_path / "p.yaml"
    save_primitive(path, fitted())
    return path, path.read_text()


def test_corrupted_truncated_and_edited_files_give_clear_errors(tmp_path):
    path, text = _saved_text(tmp_path)
    path.write_bytes(b"\x00\xff garbage [")
    with pytest.raises(ConfigError, match="p.yaml"):
        load_primitive(path)
    for cut in (len(text) // 3, len(text) // 2, text.index("source:"), len(text) - 10):
        path.write_text(text[:cut])
        with pytest.raises(ConfigError):
            load_primitive(path)
    path.write_text(text.replace("25.0", "26.0", 1))
    with pytest.raises(ConfigError, match="checksum"):
        load_primitive(path)
    path.write_text("")
    with pytest.raises(ConfigError, match="empty"):
        load_primitive(path)


def _edited(tmp_path, change):
    path = tmp_path / "e.yaml"
    data = yaml.safe_load(_saved_text(tmp_path)[1])
    change(data)
    data["checksum"] = "none"
    path.write_text(yaml.safe_dump(data))
    return path


@pytest.mark.parametrize(("change", "key"), [
    (lambda d: d["weights"][1].pop(), "weights[1]"),
    (lambda d: d["weights"].pop(), "weights"),
    (lambda d: d["y0"].pop(), "goal"),
    (lambda d: d.update(dof_names=["x"]), "dof_names"),
    (lambda d: d["weights"][2].__setitem__(5, float("nan")), "weights[2]"),
    (lambda d: d.update(formulation="fancy"), "formulation"),
    (lambda d: d.update(n_bfs=0), "n_bfs"),
    (lambda d: d.update(raduis=1), "raduis"),
    (lambda d: d.pop("weights"), "weights"),
])
def test_wrong_content_names_the_key(tmp_path, change, key):
    with pytest.raises(ConfigError) as err:
        load_primitive(_edited(tmp_path, change))
    assert key in str(err.value) and "e.yaml" in str(err.value)


def test_hand_written_file_with_checksum_none_loads(tmp_path):
    back = load_primitive(_edited(tmp_path, lambda d: None))
    np.testing.assert_array_equal(back.rollout().y, fitted().rollout().y)


def test_saving_is_atomic(tmp_path, monkeypatch):
    path, text = _saved_text(tmp_path)

    def broken(*args, **kwargs):
        raise RuntimeError("disk full")

    monkeypatch.setattr(yaml, "safe_dump", broken)
    with pytest.raises(RuntimeError):
        save_primitive(path, fitted(name="other"))
    with pytest.raises(RuntimeError):
        save_primitive(tmp_path / "new.yaml", fitted(name="other"))
    assert path.read_text() == text
    assert sorted(p.name for p in tmp_path.iterdir()) == ["p.yaml"]
