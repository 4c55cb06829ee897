"""`wbqp dmp learn | roll | study` and the rhythmic DMP (pydmps 0.2 rhythmic semantics)."""

import csv

import numpy as np
import pytest

from wbqp.cli import main
from wbqp.dmp import Demo, RhythmicDMP, load_primitive, save_demo

S = np.linspace(0.0, 1.0, 100)
MJ = 10 * S**3 - 15 * S**4 + 6 * S**5


@pytest.fixture
def demo_file(tmp_path):
    path = tmp_path / "reach.yaml"
    save_demo(path, Demo.sampled(np.stack((MJ, 0.5 * MJ, 0.1 + 0 * MJ), axis=1), 0.01, dof_names=["x", "y", "z"]))
    return path


def test_learn_and_roll(tmp_path, demo_file, capsys):
    prim, out = tmp_path / "prim.yaml", tmp_path / "path.csv"
    assert main(["dmp", "learn", str(demo_file), "-o", str(prim), "--n-bfs", "30", "--formulation", "robust",
                 "--labels", "pick,reach"]) == 0
    dmp = load_primitive(prim)
    assert (dmp.name, dmp.labels, dmp.n_bfs, dmp.formulation) == ("reach", ["pick", "reach"], 30, "robust")
    assert main(["dmp", "roll", str(prim), "-o", str(out), "--goal", "1.2", "0.4", "0.3", "--tau", "2",
                 "--json"]) == 0
    rows = list(csv.reader(out.open()))
    assert rows[0] == ["t", "x", "y", "z"]
    assert len(rows) - 1 == int(100 / 2)
    table = np.array(rows[1:], dtype=float)
    np.testing.assert_array_equal(table[:, 1:], dmp.rollout(goal=[1.2, 0.4, 0.3], tau=2.0).y)
    assert '"rows": 50' in capsys.readouterr().out


def test_cli_errors_exit_2_without_traceback(tmp_path, demo_file, capsys):
    prim = tmp_path / "prim.yaml"
    assert main(["dmp", "learn", str(demo_file), "-o", str(prim)]) == 0
    assert main(["dmp", "roll", str(prim), "-o", str(tmp_path / "p.csv"), "--goal", "1", "2"]) == 2
    assert main(["dmp", "learn", str(tmp_path / "missing.yaml"), "-o", str(prim)]) == 2
    err = capsys.readouterr().err
    assert "--goal: expected 3 values" in err and "missing.yaml" in err and "Traceback" not in err
    assert not (tmp_path / "p.csv").exists()
    bad = {"--goal: expected 3 values": ["--goal", "1"],
           "argument --start: expected a finite number, got nan": ["--start", "0", "nan", "0"],
           "prim.yaml), got 4": ["--goal", "1", "2", "3", "4"]}
    for needle, argv in bad.items():
        try:
            rc = main(["dmp", "roll", str(prim), "-o", str(tmp_path / "p.csv"), *argv])
        except SystemExit as exc:  # an argparse usage error (a flag's value)
            rc = exc.code
        assert rc == 2
        assert needle in capsys.readouterr().err
    assert not (tmp_path / "p.csv").exists()


def test_study_writes_csv_and_figures(tmp_path, monkeypatch):
    from wbqp.dmp import study

    monkeypatch.setattr(study, "SETTINGS", (("n_bfs", (10, 50), {"tau": 1.0, "dt": 0.01}),
                                            ("tau", (1.0, 2.0), {"n_bfs": 30, "dt": 0.01})))
    assert main(["dmp", "study", "-o", str(tmp_path / "st"), "--repeats", "1"]) == 0
    rows = list(csv.DictReader((tmp_path / "st" / "study.csv").open()))
    assert [r["parameter"] for r in rows] == ["n_bfs", "n_bfs", "tau", "tau"]
    assert float(rows[1]["err_fwd"]) < float(rows[0]["err_fwd"])  # more basis functions, closer to the demo
    for name in ("paths_n_bfs.png", "paths_tau.png", "errors.png"):
        assert (tmp_path / "st" / name).read_bytes()[:4] == b"\x89PNG"


def test_study_failing_midway_keeps_the_previous_study(tmp_path, monkeypatch):
    """The study's files are staged: a failure while writing the figures leaves the earlier study.csv and
    figures as they were and no temporary file behind (issue 12)."""
    from wbqp.dmp import study

    monkeypatch.setattr(study, "SETTINGS", (("n_bfs", (10, 50), {"tau": 1.0, "dt": 0.01}),))
    out = tmp_path / "st"
    assert main(["dmp", "study", "-o", str(out), "--repeats", "1"]) == 0
    before = {p.name: p.read_bytes() for p in out.iterdir()}
    import matplotlib.figure

    def broken(self, *a, **k):
        raise OSError("disk full")

    monkeypatch.setattr(matplotlib.figure.Figure, "savefig", broken)
    monkeypatch.setattr(study, "SETTINGS", (("n_bfs", (20, 40), {"tau": 1.0, "dt": 0.01}),))
    assert main(["dmp", "study", "-o", str(out), "--repeats", "1"]) != 0
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before


def test_rhythmic_matches_pydmps_and_repeats():
    pydmps = pytest.importorskip("pydmps")
    t = np.linspace(0, 2 * np.pi, 100)
    demo = np.array([np.sin(t), np.cos(2 * t) + 0.3])
    for n_bfs, dt, tau in ((50, 0.01, 1.0), (20, 0.005, 2.0)):
        ref = pydmps.DMPs_rhythmic(n_dmps=2, n_bfs=n_bfs, dt=dt)
        ref.imitate_path(demo.copy())
        y, _, _ = ref.rollout(tau=tau)
        dmp = RhythmicDMP(n_bfs=n_bfs, dt=dt).fit(demo.T)
        assert np.abs(dmp.rollout(tau=tau).y - y).max() < 1e-9
    roll = RhythmicDMP(n_bfs=50, dt=0.01).fit(demo.T).rollout(periods=4.0)
    period = int(2 * np.pi / 0.01)
    np.testing.assert_allclose(roll.y[-period:], roll.y[-2 * period:-period], atol=0.02)  # a limit cycle


def test_roll_a_pose_primitive(tmp_path):
    q = [[0.0, 0.0, np.sin(0.3 * m), np.cos(0.3 * m)] for m in MJ]
    path = tmp_path / "pose.yaml"
    save_demo(path, Demo.sampled(np.stack((MJ, 0.5 * MJ, 0 * MJ), axis=1), 0.01, orientations=np.array(q)))
    prim, out = tmp_path / "prim.yaml", tmp_path / "pose.csv"
    assert main(["dmp", "learn", str(path), "-o", str(prim), "--n-bfs", "20", "--formulation", "robust"]) == 0
    assert main(["dmp", "roll", str(prim), "-o", str(out), "--q-goal", "0", "0", "0.2", "0.9797959"]) == 0
    rows = list(csv.reader(out.open()))
    assert rows[0] == ["t", "dof0", "dof1", "dof2", "qx", "qy", "qz", "qw"]
    np.testing.assert_allclose(np.array(rows[-1][4:], dtype=float), [0, 0, 0.2, 0.9797959], atol=0.01)
