"""Demo YAML (load/save, clear errors) and the path metrics."""

import numpy as np
import pytest

from wbqp.dmp import Demo, DiscreteDMP, PoseDMP, load_demo, path_errors, save_demo
from wbqp.errors import ConfigError, InputError

POS = [[0.1 * k, 0.2, 0.05 * k] for k in range(5)]
QUAT = [[0.0, 0.0, np.sin(0.1 * k), np.cos(0.1 * k)] for k in range(5)]


def write(tmp_path, text):
    path = tmp_path / "demo.yaml"
    path.write_text(text)
    return path


def test_demo_round_trip(tmp_path):
    demo = Demo(np.array([0.0, 0.01, 0.03, 0.04, 0.06]), np.array(POS), np.array(QUAT), frame="base_link",
                dof_names=["x", "y", "z"], meta={"camera": "c920"})
    save_demo(tmp_path / "d.yaml", demo)
    back = load_demo(tmp_path / "d.yaml")
    np.testing.assert_array_equal(back.timestamps, demo.timestamps)
    np.testing.assert_array_equal(back.positions, demo.positions)
    np.testing.assert_array_equal(back.orientations, demo.orientations)
    assert (back.frame, back.dof_names, back.meta, back.dt) == ("base_link", ["x", "y", "z"], {"camera": "c920"},
                                                                None)
    sampled = Demo.sampled(np.array(POS), 0.02)
    save_demo(tmp_path / "s.yaml", sampled)
    assert "dt: 0.02" in (tmp_path / "s.yaml").read_text()
    assert load_demo(tmp_path / "s.yaml").timestamps[-1] == pytest.approx(0.08)


def test_demo_with_one_dof_and_fitting_from_demo(tmp_path):
    path = write(tmp_path, "frame: base_link\ndt: 0.1\npositions: [0.0, 0.2, 0.5, 0.9, 1.0]\n")
    demo = load_demo(path)
    assert demo.positions.shape == (5, 1)
    dmp = DiscreteDMP.from_demo(demo, n_bfs=10, dt=0.01)
    assert dmp.n_dofs == 1 and dmp.source == str(path)
    pose = PoseDMP.from_demo(Demo.sampled(np.array(POS), 0.1, orientations=np.array(QUAT)), n_bfs=10)
    assert pose.rollout().q.shape[1] == 4


@pytest.mark.parametrize(("text", "key", "what"), [
    ("dt: 0.1\npositions: [[0, 0], [1, 1]]\n", "positions", "at least 3"),
    ("dt: 0.1\npositions: [[0, 0], [1, .nan], [2, 2]]\n", "positions[1]", "NaN"),
    ("timestamps: [0, 0.2, 0.1]\npositions: [[0], [1], [2]]\n", "timestamps", "strictly increasing"),
    ("timestamps: [0, 0.1, 0.1]\npositions: [[0], [1], [2]]\n", "timestamps", "strictly increasing"),
    ("timestamps: [0, 0.1]\npositions: [[0], [1], [2]]\n", "timestamps", "3 finite"),
    ("dt: 0.1\ntimestamps: [0, 0.1, 0.2]\npositions: [[0], [1], [2]]\n", "dt", "exactly one"),
    ("positions: [[0], [1], [2]]\n", "dt", "exactly one"),
    ("dt: -0.1\npositions: [[0], [1], [2]]\n", "dt", "> 0"),
    ("dt: 0.1\npositions: [[0, 1], [1], [2, 3]]\n", "positions[1]", "row of 2"),
    ("dt: 0.1\npositions: [[0], [1], [2]]\norientations: [[0, 0, 0, 1], [0, 0, 0, 1]]\n", "orientations", "3 rows"),
    ("dt: 0.1\npositions: [[0], [1], [2]]\norientations: [[0, 0, 0, 1], [0, 0, 0, 2], [0, 0, 0, 1]]\n",
     "orientations", "unit"),
    ("dt: 0.1\npositions: [[0], [1], [2]]\ndof_names: [x, y]\n", "dof_names", "1 names"),
    ("dt: 0.1\npositions: [[0], [1], [2]]\nframes: odom\n", "frames", "unknown key"),
])
def test_bad_demo_files_name_the_key(tmp_path, text, key, what):
    with pytest.raises(ConfigError) as err:
        load_demo(write(tmp_path, text))
    assert key in str(err.value) and what in str(err.value) and "demo.yaml" in str(err.value)


def test_bad_demo_arrays():
    with pytest.raises(InputError, match="at least 3"):
        Demo([0, 1], [[0], [1]])
    with pytest.raises(InputError, match="increasing"):
        Demo([0, 1, 1], [[0], [1], [2]])
    with pytest.raises(InputError, match="NaN"):
        DiscreteDMP().fit([[0.0], [np.nan], [1.0]])
    with pytest.raises(InputError, match="increasing"):
        DiscreteDMP().fit([[0.0], [0.5], [1.0]], timestamps=[0.0, 0.2, 0.1])


def brute_force(P, Q):
    d = np.linalg.norm(P[:, None, :] - Q[None, :, :], axis=2)
    return d.min(axis=1).mean(), d.min(axis=0).mean(), max(d.min(axis=1).max(), d.min(axis=0).max())


def test_path_errors_match_brute_force_and_are_directional():
    rng = np.random.default_rng(7)
    P, Q = rng.normal(size=(200, 3)), rng.normal(size=(150, 3))
    np.testing.assert_allclose(path_errors(P, Q), brute_force(P, Q), rtol=1e-12)
    short = np.array([[0.0, 0.0], [1.0, 0.0]])
    long = np.stack((np.linspace(0, 3, 31), np.zeros(31)), axis=1)
    err = path_errors(short, long)
    assert err.forward == 0.0 and err.reverse == pytest.approx(23.5 / 31) and err.hausdorff == pytest.approx(2.0)
    with pytest.raises(InputError):
        path_errors(P, Q[:, :2])


def shape(s):
    return np.stack((10 * s**3 - 15 * s**4 + 6 * s**5, np.sin(np.pi * s) ** 2), axis=1)


def test_timestamps_map_the_demo_onto_the_run_time():
    rng = np.random.default_rng(5)
    ts = np.sort(np.concatenate(([0.0, 2.0], rng.uniform(0, 2.0, 198))))
    uneven = DiscreteDMP(n_bfs=50, dt=0.005).fit(shape(ts / 2.0), timestamps=ts)
    even = DiscreteDMP(n_bfs=50, dt=0.005).fit(shape(np.linspace(0, 1, 200)), dt=0.01)
    assert np.abs(uneven.rollout().y - even.rollout().y).max() < 2e-3
    same = DiscreteDMP(n_bfs=50, dt=0.005).fit(shape(np.linspace(0, 1, 200)), timestamps=np.arange(200) * 0.01)
    np.testing.assert_allclose(same.rollout().y, even.rollout().y, atol=1e-12)


def test_demo_keeps_the_recorder_flags(tmp_path):
    demo = Demo(np.arange(5) * 0.1, np.zeros((5, 3)), dropped_frames=[2], interpolated=[2])
    save_demo(tmp_path / "d.yaml", demo)
    back = load_demo(tmp_path / "d.yaml")
    assert back.dropped_frames == [2] and back.interpolated == [2]
    (tmp_path / "bad.yaml").write_text((tmp_path / "d.yaml").read_text().replace("interpolated: [2]",
                                                                                  "interpolated: [x]"))
    with pytest.raises(ConfigError, match="interpolated"):
        load_demo(tmp_path / "bad.yaml")
