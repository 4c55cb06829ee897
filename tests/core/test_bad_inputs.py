"""Bad inputs, as a table: each row makes an input, runs one ``wbqp`` command and expects its exit code, words of
its one-line error (file and key) and an untouched pre-existing output file (same sha256).

A row is ``(id, make, code, words)``; ``make(tmp_path)`` writes what the command needs and returns its argv. The
argv's output (``-o FILE`` or ``--out DIR``, whose ``summary.csv`` is the file checked) exists before the command.
"""

from __future__ import annotations

import hashlib
import shutil
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest
import yaml

import wbqp
from wbqp.cli import main

ROOT = Path(wbqp.__file__).resolve().parent
EXPERIMENTS = Path(__file__).resolve().parents[2] / "experiments"  # the checkout's (not installed)
ROBOTS = ROOT / "robots" / "data"
CONTROLLERS = ROOT / "control" / "data"
RECORD_DATA = ROOT / "record" / "data"
OLD = b"an earlier output that must survive\n"


def _w(path: Path, text: str) -> None:
    path.write_text(text)


def _edit(src: Path, dst: Path, edit: Callable[[dict], None]) -> Path:
    data = yaml.safe_load(src.read_text())
    edit(data)
    dst.write_text(yaml.safe_dump(data, sort_keys=False))
    return dst


def _experiment(tmp: Path, edit: Callable[[dict], None], name: str = "youbot_arm_only.yaml") -> Path:
    """A copy of a shipped experiment (with its controllers folder), edited; short runs."""
    if not (tmp / "controllers").exists():
        shutil.copytree(EXPERIMENTS / "controllers", tmp / "controllers")

    def short(d: dict) -> None:
        d.setdefault("run", {})["max_time"] = 0.3
        edit(d)

    return _edit(EXPERIMENTS / name, tmp / name, short)


def run(tmp: Path, edit: Callable[[dict], None], *extra: str) -> list[str]:
    return ["run", str(_experiment(tmp, edit)), "-o", str(tmp / "out.npz"), *extra]


def compare(tmp: Path, edit: Callable[[dict], None], *extra: str) -> list[str]:
    return ["compare", str(_experiment(tmp, edit)), "--out", str(tmp / "out"), "--goals", "1", "--trials", "1",
            "--no-figures", "--quiet", *extra]


def controller(tmp: Path, edit: Callable[[dict], None], src: str = "qp_youbot.yaml") -> list[str]:
    """``wbqp run`` of the whole-body experiment with an edited copy of a shipped controller."""
    path = _edit(CONTROLLERS / src, tmp / src, edit)
    return run(tmp, lambda d: d.update(start={**d["start"], "base_locked": False}), "--controller", str(path))


def robot(tmp: Path, edit: Callable[[dict], None], urdf: Callable[[str], str] | None = None) -> list[str]:
    """``wbqp robot info`` of an edited copy of the youBot's YAML (and URDF)."""
    text = (ROBOTS / "youbot.urdf").read_text()
    (tmp / "youbot.urdf").write_text(urdf(text) if urdf else text)
    path = _edit(ROBOTS / "youbot.yaml", tmp / "robot.yaml", edit)
    return ["robot", "info", str(path), "--json"]


def _set(path: str, value: object) -> Callable[[dict], None]:
    """An edit that sets the dotted ``path`` (list indices as numbers) to ``value``."""
    def edit(d: dict) -> None:
        *parents, last = [int(p) if p.isdigit() else p for p in path.split(".")]
        for p in parents:
            d = d.setdefault(p, {}) if isinstance(d, dict) else d[p]
        d[last] = value
    return edit


def _rename(path: str, new: str) -> Callable[[dict], None]:
    def edit(d: dict) -> None:
        *parents, last = [int(p) if p.isdigit() else p for p in path.split(".")]
        for p in parents:
            d = d[p]
        d[new] = d.pop(last)
    return edit


def _demo_yaml(tmp: Path, positions: object) -> list[str]:
    (tmp / "demo.yaml").write_text(yaml.safe_dump({"dt": 0.01, "positions": positions}))
    return ["dmp", "learn", str(tmp / "demo.yaml"), "-o", str(tmp / "out.yaml")]


def _primitive(tmp: Path) -> Path:
    (tmp / "demo.yaml").write_text(yaml.safe_dump({"dt": 0.01, "positions": [[0.01 * i, 0.0] for i in range(50)]}))
    assert main(["dmp", "learn", str(tmp / "demo.yaml"), "-o", str(tmp / "prim.yaml")]) == 0
    return tmp / "prim.yaml"


def _library_typo(tmp: Path) -> list[str]:
    """``wbqp dmp roll`` of a learned primitive whose ``n_bfs`` key is misspelled."""
    path = _primitive(tmp)
    _w(path, path.read_text().replace("n_bfs:", "n_bsf:"))
    return ["dmp", "roll", str(path), "-o", str(tmp / "out.csv")]


def _run_file(tmp: Path, change: Callable[[dict], None]) -> list[str]:
    """A real run file (0.2 s of the arm-only experiment), rewritten with ``change`` applied; ``wbqp play --html``."""
    good = tmp / "good.npz"
    assert main(run(tmp, _set("run.max_time", 0.2))[:-2] + ["-o", str(good)]) == 0
    with np.load(good, allow_pickle=False) as npz:
        data = {k: npz[k] for k in npz.files}
    change(data)
    np.savez(tmp / "bad.npz", **data)
    return ["play", str(tmp / "bad.npz"), "--html", str(tmp / "out.html")]


def _meta_robot(name: str) -> Callable[[dict], None]:
    import json

    def change(data: dict) -> None:
        meta = json.loads(str(data["meta"]))
        meta["robot"] = name
        data["meta"] = np.array(json.dumps(meta))
    return change


def _synth(tmp: Path, *noise: str) -> list[str]:
    (tmp / "traj.csv").write_text("t,x,y,z,qx,qy,qz,qw\n0,0.5,0,0,0,0,0,1\n0.1,0.5,0,0,0,0,0,1\n")
    return ["synth-demo", str(tmp / "traj.csv"), "--camera", str(RECORD_DATA / "camera_640x400.yaml"), "--board",
            str(RECORD_DATA / "board_4x5.yaml"), "-o", str(tmp / "out.avi"), "--noise", *noise]


def _scene(tmp: Path, obstacle: dict) -> list[str]:
    (tmp / "scene.yaml").write_text(yaml.safe_dump({"obstacles": [obstacle]}))
    return ["scan", str(tmp / "scene.yaml"), "--robot", "youbot", "--q", "0", "0", "0", "2.95", "1.13", "-2.55",
            "1.79", "2.92", "--json"]


def _study(tmp: Path, data: dict) -> list[str]:
    (tmp / "study.yaml").write_text(yaml.safe_dump(data))
    return ["compare", str(tmp / "study.yaml"), "--out", str(tmp / "out")]


def _record_yaml(tmp: Path, kind: str, edit: Callable[[dict], None]) -> list[str]:
    """``wbqp record`` with an edited camera, board or extrinsic YAML (the error comes before any frame is read)."""
    files = {"camera": RECORD_DATA / "camera_640x400.yaml", "board": RECORD_DATA / "board_4x5.yaml",
             "extrinsic": RECORD_DATA / "extrinsic_example.yaml"}
    files[kind] = _edit(files[kind], tmp / f"{kind}.yaml", edit)
    return ["record", str(tmp / "no_video.avi"), "--camera", str(files["camera"]), "--board", str(files["board"]),
            "--extrinsic", str(files["extrinsic"]), "-o", str(tmp / "out.yaml")]


ROWS: list[tuple[str, Callable[[Path], list[str]], int, tuple[str, ...]]] = [
    # -- unknown keys at every level of every YAML kind, with the closest valid name
    ("experiment top: simulaton", lambda t: run(t, _rename("simulation", "simulaton")), 2,
     ("youbot_arm_only.yaml", "'simulaton'", "did you mean 'simulation'")),
    ("experiment top: comapre", lambda t: compare(t, _set("comapre", {"trials": 1})), 2,
     ("'comapre'", "did you mean 'compare'")),
    ("experiment top: executer", lambda t: run(t, _rename("executor", "executer")), 2,
     ("'executer'", "did you mean 'executor'")),
    ("experiment run.max_tme", lambda t: run(t, _rename("run.max_time", "max_tme")), 2,
     ("'run.max_tme'", "did you mean 'max_time'")),
    ("experiment executor.k_f", lambda t: run(t, _rename("executor.k_ff", "k_f")), 2,
     ("'executor.k_f'", "did you mean 'k_ff'")),
    ("experiment primitives[0].dmp.nbfs", lambda t: run(t, _rename("primitives.0.dmp.n_bfs", "nbfs")), 2,
     ("'primitives[0].dmp.nbfs'", "did you mean 'n_bfs'")),
    ("experiment compare.trails", lambda t: compare(t, _set("compare", {"trails": 2})), 2,
     ("'compare.trails'", "did you mean 'trials'")),
    ("experiment simulation.slip.multiplicatve",
     lambda t: run(t, _set("simulation.slip", {"multiplicatve": 0.1})), 2, ("did you mean 'multiplicative'",)),
    ("controller top: constrains", lambda t: controller(t, _rename("constraints", "constrains")), 2,
     ("qp_youbot.yaml", "'constrains'", "did you mean 'constraints'")),
    ("controller tasks[0].wieght", lambda t: controller(t, _rename("tasks.0.weight", "wieght")), 2,
     ("'tasks[0].wieght'", "did you mean 'weight'")),
    ("baseline wdls.lamda", lambda t: controller(t, _rename("wdls.lambda", "lamda"), "baseline_youbot.yaml"), 2,
     ("baseline_youbot.yaml", "'wdls.lamda'", "did you mean 'lambda'")),
    # -- renamed keys and values: the old name says the new one
    ("experiment start.base_fixed (now base_locked)", lambda t: run(t, _rename("start.base_locked", "base_fixed")), 2,
     ("youbot_arm_only.yaml", "'start.base_fixed'", "now base_locked")),
    ("baseline base: fixed (now locked)", lambda t: controller(t, _set("base", "fixed"), "baseline_youbot.yaml"), 2,
     ("baseline_youbot.yaml", "'base'", "now locked")),
    ("robot top: scaner", lambda t: robot(t, _rename("scanner", "scaner")), 2,
     ("robot.yaml", "'scaner'", "did you mean 'scanner'")),
    ("robot footprint.sise", lambda t: robot(t, _rename("footprint.size", "sise")), 2,
     ("'footprint.sise'", "did you mean 'size'")),
    ("scene obstacles[0].raduis", lambda t: _scene(t, {"type": "cylinder", "center": [1, 0, 0.2], "raduis": 0.1,
                                                       "height": 0.4}), 2,
     ("scene.yaml", "'obstacles[0].raduis'", "did you mean 'radius'")),
    ("demo top: positons", lambda t: _w(t / "d.yaml", "dt: 0.01\npositons: [[0], [1], [2]]\n") or
     ["dmp", "learn", str(t / "d.yaml"), "-o", str(t / "out.yaml")], 2, ("d.yaml", "'positons'", "'positions'")),
    ("study top: studdy", lambda t: _study(t, {"name": "s", "studdy": {"formulations": ["classic"]}}), 2,
     ("study.yaml", "'studdy'", "did you mean 'study'")),
    ("study.formulation", lambda t: _study(t, {"study": {"formulation": ["classic"]}}), 2,
     ("'study.formulation'", "did you mean 'formulations'")),
    ("camera top: fsp", lambda t: _record_yaml(t, "camera", _rename("fps", "fsp")), 2,
     ("camera.yaml", "'fsp'", "did you mean 'fps'")),
    ("board top: marker_lenght", lambda t: _record_yaml(t, "board", _rename("marker_length", "marker_lenght")), 2,
     ("board.yaml", "did you mean 'marker_length'")),
    ("extrinsic T_base_camera.positon",
     lambda t: _record_yaml(t, "extrinsic", _rename("T_base_camera.position", "positon")), 2,
     ("extrinsic.yaml", "'T_base_camera.positon'", "did you mean 'position'")),
    ("primitive library entry: n_bsf", lambda t: _library_typo(t), 2,
     ("prim.yaml", "'n_bsf'", "did you mean 'n_bfs'")),
    # -- bad values
    ("QP joint_weights negative", lambda t: controller(t, _set("joint_weights", [1, 1, 1, -1, 1, 1, 1, 1])), 2,
     ("qp_youbot.yaml", "'joint_weights'", "positive definite")),
    ("QP Wx with a negative eigenvalue",
     lambda t: controller(t, _set("tasks.0.Wx", (np.eye(6) + 2 * np.eye(6)[::-1]).tolist())), 2,
     ("'tasks[0].Wx'", "positive semidefinite", "eigenvalue")),
    ("QP Wx asymmetric", lambda t: controller(t, _set("tasks.0.Wx", (np.eye(6) + np.eye(6, k=1)).tolist())), 2,
     ("'tasks[0].Wx'", "symmetric")),
    ("baseline Wq negative",
     lambda t: controller(t, _set("wdls.Wq", [1, 1, -1, 1, 1]), "baseline_youbot.yaml"), 2,
     ("'wdls.Wq'", "positive definite")),
    ("baseline Wx negative",
     lambda t: controller(t, _set("wdls.Wx", [1, 1, -1, 0, 0, 0]), "baseline_youbot.yaml"), 2,
     ("'wdls.Wx'", "positive semidefinite")),
    ("QP damping 1e300", lambda t: controller(t, _set("damping", 1e300)), 2, ("'damping'", "damping from 0 to 1000")),
    ("baseline lambda 1e300", lambda t: controller(t, _set("wdls.lambda", 1e300), "baseline_youbot.yaml"), 2,
     ("'wdls.lambda'", "damping from 0 to 1000")),
    ("QP velocity.scale switches the limit off", lambda t: controller(t, _set("constraints.velocity.scale", 50)), 2,
     ("'constraints.velocity.scale'", "<= 1")),
    ("QP joint_position.gain > 1", lambda t: controller(t, _set("constraints.joint_position.gain", 5)), 2,
     ("'constraints.joint_position.gain'", "<= 1")),
    ("QP joint_position.gain negative", lambda t: controller(t, _set("constraints.joint_position.gain", -0.5)), 2,
     ("'constraints.joint_position.gain'", "ratio from 0 to 1", "got -0.5")),
    ("QP negative acceleration limit",
     lambda t: controller(t, _set("constraints.acceleration", {"max": [1, 1, 1, 1, -1, 1, 1, 1]})), 2,
     ("qp_youbot.yaml", "'constraints.acceleration.max[4]'", "acceleration", "from 0 to 10000", "got -1")),
    ("QP zero acceleration limit",
     lambda t: controller(t, _set("constraints.acceleration", {"max": [1, 1, 1, 1, 0, 1, 1, 1]})), 2,
     ("qp_youbot.yaml", "'constraints.acceleration.max'", "> 0")),
    ("QP unknown frame in a task", lambda t: controller(t, _set("tasks.0.frame", "no_such_frame")), 2,
     ("qp_youbot.yaml", "'tasks[0].frame'", "no_such_frame")),
    ("start.arm outside the joint limits", lambda t: run(t, _set("start", {"base": [0, 0, 0], "base_locked": True,
                                                                          "arm": [2.9, 1.1, -2.5, 1.7, 9.0]})), 2,
     ("'start.arm'", "arm_joint_5", "outside")),
    ("unknown demo shape", lambda t: run(t, _set("primitives.0.demo.shape", "spiral")), 2,
     ("'primitives[0].demo.shape'", "spiral")),
    ("negative demo duration", lambda t: run(t, _set("primitives.0.demo.duration", -4.0)), 2,
     ("'primitives[0].demo.duration'", "> 0")),
    ("demo duration of a year", lambda t: run(t, _set("primitives.0.demo.duration", 3.2e7)), 2,
     ("'primitives[0].demo.duration'", "duration [s] from 0 to 86400", "got 3.2e+07")),
    ("experiment goal absurd", lambda t: run(t, _set("primitives.0.goals", [[0.5, 0.1, 1e308]])), 2,
     ("'primitives[0].goals[0]'", "entry 2", "position coordinate [m] from -1000 to 1000", "got 1e+308")),
    ("experiment demo end absurd", lambda t: run(t, _set("primitives.0.demo.end", [0.5, 1e300, 0.0])), 2,
     ("'primitives[0].demo.end[1]'", "from -1000 to 1000")),
    ("demo file positions not finite", lambda t: _demo_yaml(t, [[0.0], [float("nan")], [1.0]]), 2,
     ("demo.yaml", "'positions[1]'", "finite")),
    ("demo file positions absurd", lambda t: _demo_yaml(t, [[0.0], [1e308], [1.0]]), 2,
     ("demo.yaml", "'positions[1]'", "demonstration position", "from -1000 to 1000", "got 1e+308")),
    ("synth-demo --noise blur=nan", lambda t: _synth(t, "blur=nan"), 2, ("--noise", "blur=nan", "finite")),
    ("synth-demo --noise jitter=inf", lambda t: _synth(t, "jitter=inf"), 2, ("--noise", "finite")),
    ("run file scan_points of the wrong shape",
     lambda t: _run_file(t, lambda d: d.update(scan_points=np.zeros((len(d["scan_t"]), 3), np.float32))), 2,
     ("bad.npz", "'scan_points'", "(S, B, 2)")),
    ("run file q_true of the wrong width",
     lambda t: _run_file(t, lambda d: d.update(q_true=d["q_true"][:, :5], q_odom=d["q_odom"][:, :5],
                                               qd_cmd=d["qd_cmd"][:, :5])), 2,
     ("bad.npz", "'q_true'", "8 columns")),
    ("run file of an unknown robot", lambda t: _run_file(t, _meta_robot("r2d2")), 2,
     ("bad.npz", "'meta.robot'", "r2d2", "youbot")),
    ("Savitzky-Golay order that does not fit the window",
     lambda t: _record_yaml(t, "camera", lambda d: None) + ["--filter", "savgol", "--savgol-window", "0.1",
                                                             "--savgol-order", "5"], 2,
     ("--savgol-order 5", "window of 3 samples")),
    ("URDF with a negative mass",
     lambda t: robot(t, _set("urdf", "youbot.urdf"), lambda u: u.replace('<mass value="', '<mass value="-', 1)), 2,
     ("youbot.urdf", "mass", "negative")),
    ("URDF with lower > upper", lambda t: robot(t, _set("urdf", "youbot.urdf"),
                                                lambda u: u.replace('lower="', 'lower="9', 1)), 2,
     ("youbot.urdf", "lower", "upper")),
    ("URDF urdfdom rejects: its console text in the one line",
     lambda t: robot(t, _set("urdf", "youbot.urdf"),
                     lambda u: u.replace('<parent link="base_link"/><child link="plate_link"/>',
                                         '<parent link="no_such_link"/><child link="plate_link"/>')), 2,
     ("youbot.urdf", "parent link [no_such_link] of joint [plate_joint] not found")),
    ("controller missing type, a typo of it", lambda t: controller(t, _rename("type", "tpye")), 2,
     ("qp_youbot.yaml", "'type'", "found 'tpye'")),
    ("a number YAML reads as text", lambda t: run(t, _set("run.max_time", "1e9")), 2,
     ("'run.max_time'", "YAML reads 1e9 as text")),
    # -- sizes checked before allocating (the limit named)
    ("run.max_time 1e4", lambda t: run(t, _set("run.max_time", 1e4)), 2,
     ("'run.max_time'", "limit of 500000")),
    ("run.max_time 1e9", lambda t: run(t, _set("run.max_time", 1e9)), 2,
     ("'run.max_time'", "duration [s] from 0 to 86400", "got 1e+09")),
    ("simulation.dt 1e-5 over 60 s", lambda t: run(t, lambda d: (_set("run.max_time", 60.0)(d),
                                                                  _set("simulation.dt", 1e-5)(d))), 2,
     ("'run.max_time'", "limit")),
    ("simulation.dt 1e-9", lambda t: run(t, _set("simulation.dt", 1e-9)), 2,
     ("'simulation.dt'", "time step [s] from 1e-06 to 1")),
    ("latency_ticks 1e12", lambda t: run(t, _set("simulation.pseudo_velocity", {"latency_ticks": 10**12})), 2,
     ("'simulation.pseudo_velocity.latency_ticks'", "<= 10000")),
    ("n_bfs 1e9", lambda t: run(t, _set("primitives.0.dmp.n_bfs", 10**9)), 2,
     ("'primitives[0].dmp.n_bfs'", "<= 100000")),
    ("dmp learn --n-bfs 1e9", lambda t: _demo_yaml(t, [[0.0], [0.5], [1.0]]) + ["--n-bfs", "1000000000"], 2,
     ("argument --n-bfs", "<= 100000")),
    ("dmp.dt 1e-5 at tau 1e-3", lambda t: run(t, lambda d: (_set("primitives.0.dmp.dt", 1e-5)(d),
                                                             _set("primitives.0.dmp.tau", 1e-3)(d))), 2,
     ("'primitives[0].dmp.dt'", "limit")),
    ("dmp.dt 1e-9", lambda t: run(t, _set("primitives.0.dmp.dt", 1e-9)), 2,
     ("'primitives[0].dmp.dt'", "time step [s] from 1e-06 to 1")),
    ("demo.dt 1e-6", lambda t: run(t, _set("primitives.0.demo.dt", 1e-6)), 2, ("'primitives[0].demo.dt'", "limit")),
    ("dmp roll --duration 1e4", lambda t: ["dmp", "roll", str(_primitive(t)), "-o", str(t / "out.csv"),
                                           "--duration", "1e4"], 2, ("--duration", "limit of 500000")),
    ("dmp roll --duration 1e9", lambda t: ["dmp", "roll", str(_primitive(t)), "-o", str(t / "out.csv"),
                                           "--duration", "1e9"], 2,
     ("argument --duration", "DMP time scale", "from 0.001 to 10000", "got 1e+09")),
    ("synth-demo --noise supersample=1000000", lambda t: _synth(t, "supersample=1000000"), 2,
     ("supersample", "1 to 8")),
    # -- command-line values
    ("compare --seed -1", lambda t: compare(t, lambda d: None, "--seed", "-1"), 2, ("--seed", ">= 0")),
    ("compare --out that is a file", lambda t: _w(t / "afile", "x") or
     ["compare", str(_experiment(t, lambda d: None)), "--out", str(t / "afile"), "--quiet"], 2,
     ("--out", "afile", "existing file")),
    ("compare --out under a file", lambda t: _w(t / "afile", "x") or
     ["compare", str(_experiment(t, lambda d: None)), "--out", str(t / "afile" / "sub"), "--quiet"], 2,
     ("--out", "cannot write")),
    # -- compare stops before the first run on a broken controller or experiment
    ("compare with a controller unfit for the experiment",
     lambda t: compare(t, _set("controllers", ["baseline", "qp"])), 2,
     ("qp_youbot.yaml", "'tasks[1]'", "base is locked")),
    ("compare with a broken controller file",
     lambda t: _w(t / "broken.yaml", "type: qp\ntasks: []\n") or
     compare(t, _set("controllers", ["baseline", "broken.yaml"])), 2, ("broken.yaml", "'tasks'")),
    ("compare with online_dmp over an unlearned primitive",
     lambda t: compare(t, lambda d: (d["executor"].clear(), d["executor"].update(type="online_dmp"),
                                     d["primitives"][0].update(learn=False))), 2,
     ("'executor.type'", "online_dmp needs learned primitives")),
    ("compare with a broken executor", lambda t: compare(t, _set("executor.k_ff", -1)), 2,
     ("'executor.k_ff'", "feedback gain [1/s] from 0 to 1000", "got -1")),
]


# -- issue 26 ------------------------------------------------------------------------------------------------------
def _good_run(tmp: Path) -> Path:
    """A real run file: 0.2 s of the arm-only experiment (compressed, as wbqp run writes it)."""
    good = tmp / "good.npz"
    if not good.exists():
        assert main(run(tmp, _set("run.max_time", 0.2))[:-2] + ["-o", str(good)]) == 0
    return good


def _damaged_run(tmp: Path, edit: Callable[[bytearray], None]) -> list[str]:
    """``wbqp play --html`` of a copy of a real run file whose bytes ``edit`` changed."""
    data = bytearray(_good_run(tmp).read_bytes())
    edit(data)
    (tmp / "bad.npz").write_bytes(bytes(data))
    return ["play", str(tmp / "bad.npz"), "--html", str(tmp / "out.html")]


def _flip(marker: bytes, offset: int, n: int) -> Callable[[bytearray], None]:
    """An edit that inverts the bits of ``n`` bytes, ``offset`` bytes after ``marker`` (a member's name)."""
    def edit(data: bytearray) -> None:
        i = data.index(marker) + offset
        data[i:i + n] = bytes(b ^ 0xFF for b in data[i:i + n])
    return edit


def _npy_as_npz(tmp: Path) -> list[str]:
    """``wbqp play`` of a plain .npy array renamed .npz (np.load returns an array, not an archive)."""
    np.save(tmp / "x.npy", np.zeros(3))
    (tmp / "x.npy").rename(tmp / "bad.npz")
    return ["play", str(tmp / "bad.npz"), "--html", str(tmp / "out.html")]


def _urdf_robot(tmp: Path, edit: Callable[[str], str], *argv: str) -> list[str]:
    """``wbqp robot info`` (or ``argv``) of the youBot with an edited URDF."""
    return robot(tmp, _set("urdf", "youbot.urdf"), edit)[:2] + [str(tmp / "robot.yaml"), *argv] if argv else \
        robot(tmp, _set("urdf", "youbot.urdf"), edit)


def _robot_run(tmp: Path, edit_robot: Callable[[dict], None], urdf: Callable[[str], str] | None = None,
               *extra: str) -> list[str]:
    """``wbqp run`` of the arm-only experiment on an edited copy of the youBot's YAML (and URDF)."""
    robot(tmp, lambda d: (_set("urdf", "youbot.urdf")(d), edit_robot(d)), urdf)
    return run(tmp, _set("robot", "robot.yaml"), *extra)


def _zero_mass(urdf: str) -> str:
    """The youBot URDF with zero mass and inertia on arm_link_5 and every link welded to it."""
    zero = '<inertial><mass value="0"/><inertia ixx="0" iyy="0" izz="0" ixy="0" ixz="0" iyz="0"/></inertial>'
    for link in ("arm_link_5", "gripper_palm_link", "gripper_finger_link_l", "gripper_finger_link_r"):
        urdf = urdf.replace(f'<link name="{link}">', f'<link name="{link}">{zero}')
    return urdf.replace('<link name="gripper_tcp"/>', f'<link name="gripper_tcp">{zero}</link>')


def _locked_urdf(urdf: str) -> str:
    """arm_joint_1 with velocity="0" (issue 26 item 3)."""
    return urdf.replace('upper="5.899212871740834" velocity="1.5707963267948966"',
                        'upper="5.899212871740834" velocity="0"')


def _bench(tmp: Path, *extra: str) -> list[str]:
    return ["bench", "--config", "qp_youbot", "--experiment", str(EXPERIMENTS / "youbot_whole_body.yaml"),
            "--ticks", "5", *extra]


def _video(tmp: Path, keep: float = 1.0) -> Path:
    """A synthetic board video of 30 frames (wbqp synth-demo), its first ``keep`` share of bytes kept."""
    rows = ["t,x,y,z,qx,qy,qz,qw", *(f"{k / 30},{0.002 * k},0,0.5,0,0,0,1" for k in range(30))]
    (tmp / "traj.csv").write_text("\n".join(rows) + "\n")
    full = tmp / "full.avi"
    assert main(["synth-demo", str(tmp / "traj.csv"), "--camera", str(RECORD_DATA / "camera_640x400.yaml"),
                 "--board", str(RECORD_DATA / "board_4x5.yaml"), "-o", str(full)]) == 0
    data = full.read_bytes()
    (tmp / "v.avi").write_bytes(data[: int(len(data) * keep)])
    return tmp / "v.avi"


def _record(tmp: Path, video: Path, *extra: str) -> list[str]:
    return ["record", str(video), "--camera", str(RECORD_DATA / "camera_640x400.yaml"), "--board",
            str(RECORD_DATA / "board_4x5.yaml"), "-o", str(tmp / "out.yaml"), *extra]


def _synth_trajectory(tmp: Path, content: bytes) -> list[str]:
    """``wbqp synth-demo`` of a TRAJ.csv holding ``content``."""
    argv = _synth(tmp)[:-1]  # without --noise
    (tmp / "traj.csv").write_bytes(content)
    return argv


def _one_tick(data: dict) -> None:
    """A run file cut to its first tick (every per-tick array, the first scan)."""
    T = data["t"].shape[0]
    for k, v in list(data.items()):
        if k.startswith("scan_") or (k not in ("reasons", "info_names") and v.ndim >= 1 and v.shape[0] == T):
            data[k] = v[:1]


ROWS += [
    # item 1: a run file whose compressed data or checksum is damaged
    ("run file with damaged compressed data", lambda t: _damaged_run(t, _flip(b"q_true.npy", 100, 64)), 2,
     ("bad.npz", "'q_true'", "expected a run file (.npz), cannot read it: the file is damaged", "Error -3")),
    ("run file with one byte changed", lambda t: _damaged_run(t, _flip(b"q_true.npy", 400, 1)), 2,
     ("bad.npz", "'q_true'", "cannot read it: the file is damaged")),
    # item 13: a run file missing its last 40 bytes; random bytes as a states file; a pickle
    ("run file missing its last 40 bytes", lambda t: _damaged_run(t, lambda d: d.__delitem__(slice(-40, None))), 2,
     ("bad.npz", "cannot read it: the file is truncated")),
    ("states file of random bytes", lambda t: (t / "s.npz").write_bytes(np.random.default_rng(0).bytes(200)) and
     _bench(t, "--states", str(t / "s.npz"), "--quiet"), 2,
     ("s.npz", "expected a states file written by wbqp bench --save-states (.npz)", "not an .npz (zip) archive")),
    ("run file holding a pickle", lambda t: np.savez(t / "bad.npz", t=np.array([{"a": 1}], dtype=object)) or
     ["play", str(t / "bad.npz"), "--html", str(t / "out.html")], 2, ("bad.npz", "'t'", "Python objects (pickles)")),
    ("a .npy file named .npz", _npy_as_npz, 2, ("bad.npz", "not an .npz (zip) archive")),
    # item 2, 12: outputs checked before any work (the recording, the run, the video)
    ("bench --save-states under a file", lambda t: _w(t / "afile", "x") or
     _bench(t, "--save-states", str(t / "afile" / "states.npz"), "--quiet"), 2,
     ("--save-states", "afile/states.npz", "cannot write the output file here", "afile is a file, not a folder")),
    ("bench --json into a directory", lambda t: (t / "adir").mkdir() or _bench(t, "--json", str(t / "adir")), 2,
     ("--json", "adir", "expected an output file, got an existing directory")),
    ("run -o under a file, checked before the experiment is read", lambda t: _w(t / "afile", "x") or
     ["run", str(t / "no_such_experiment.yaml"), "-o", str(t / "afile" / "r.npz")], 2,
     ("-o", "afile/r.npz", "afile is a file, not a folder")),
    ("run -o a directory", lambda t: (t / "adir").mkdir() or run(t, lambda d: None)[:-2] + ["-o", str(t / "adir")],
     2, ("-o", "adir", "expected an output file, got an existing directory")),
    ("record -o under a file, checked before the video is read", lambda t: _w(t / "afile", "x") or
     _record(t, t / "no_such_video.avi")[:-2] + ["-o", str(t / "afile" / "demo.yaml")], 2,
     ("-o", "afile/demo.yaml", "a file, not a folder")),
    ("bench --save-states under a file, checked before the experiment is read", lambda t: _w(t / "afile", "x") or
     ["bench", "--config", "qp_youbot", "--experiment", str(t / "no_such.yaml"), "--save-states",
      str(t / "afile" / "s.npz")], 2, ("--save-states", "a file, not a folder")),
    ("synth-demo -o under a file", lambda t: _w(t / "afile", "x") or _synth(t)[:-3] +
     ["-o", str(t / "afile" / "v.avi")], 2, ("-o", "afile/v.avi", "a file, not a folder")),
    ("synth-demo -o frames folder that is a file", lambda t: _w(t / "frames", "x") or _synth(t)[:-3] +
     ["-o", str(t / "frames")], 2, ("-o", "frames", "expected an output folder, got an existing file")),
    ("synth-demo --truth a directory", lambda t: (t / "adir").mkdir() or _synth(t)[:-1] + ["--truth", str(t / "adir")],
     2, ("--truth", "adir", "existing directory")),
    ("dmp learn -o a directory", lambda t: (t / "adir").mkdir() or _demo_yaml(t, [[0.0], [0.5], [1.0]])[:-1] +
     [str(t / "adir")], 2, ("-o", "adir", "existing directory")),
    ("dmp roll -o under a file", lambda t: _w(t / "afile", "x") or
     ["dmp", "roll", str(_primitive(t)), "-o", str(t / "afile" / "p.csv")], 2, ("-o", "a file, not a folder")),
    ("dmp study -o a file", lambda t: _w(t / "afile", "x") or ["dmp", "study", "-o", str(t / "afile")], 2,
     ("-o", "afile", "expected an output folder, got an existing file")),
    ("play --html a directory", lambda t: (t / "adir").mkdir() or ["play", str(_good_run(t)), "--html", str(t / "adir")],
     2, ("--html", "adir", "existing directory")),
    ("sweep --out under a file", lambda t: _w(t / "afile", "x") or
     ["sweep", str(_experiment(t, lambda d: None)), "--set", "run.max_time=0.2", "--out", str(t / "afile" / "s")], 2,
     ("--out", "a file, not a folder")),
    ("ros controller --record under a file", lambda t: _w(t / "afile", "x") or
     ["ros", "controller", "--robot", "youbot", "--record", str(t / "afile" / "r.npz")], 2,
     ("--record", "a file, not a folder")),
    # item 13: the flag named, the port range
    ("dmp learn --n-bfs 0", lambda t: _demo_yaml(t, [[0.0], [0.5], [1.0]]) + ["--n-bfs", "0"], 2,
     ("dmp learn: argument --n-bfs", "expected an integer >= 1, got 0")),
    ("compare --address with a port out of range", lambda t: compare(t, lambda d: None, "--engine", "ray",
                                                                     "--address", "127.0.0.1:99999"), 2,
     ("--address 127.0.0.1:99999", "a TCP port from 1 to 65535", "got 99999")),
    # item 4: finite but absurd values, in every YAML kind and flag
    ("robot base.velocity_limits 1e308", lambda t: robot(t, _set("base.velocity_limits", [1e308, 1e308, 1e308])), 2,
     ("robot.yaml", "'base.velocity_limits[0]'", "linear speed [m/s] from 0 to 10", "got 1e+308")),
    ("robot base yaw rate 1e3", lambda t: robot(t, _set("base.velocity_limits", [2.0, 2.0, 1e3])), 2,
     ("'base.velocity_limits[2]'", "angular speed [rad/s] from 0 to 100")),
    ("robot footprint 1e308", lambda t: robot(t, _set("footprint.size", [1e308, 0.4])), 2,
     ("'footprint.size[0]'", "length on the robot [m] from -10 to 10")),
    ("robot scanner range_max 1e308", lambda t: robot(t, _set("scanner.range_max", 1e308)), 2,
     ("'scanner.range_max'", "length or distance [m] from 0 to 1000")),
    ("robot scanner angle in degrees", lambda t: robot(t, _set("scanner.angle_max", 135)), 2,
     ("'scanner.angle_max'", "an angle [rad]", "angles are in radians")),
    ("robot scanner beams 1e9", lambda t: robot(t, _set("scanner.beams", 10**9)), 2, ("'scanner.beams'", "100000")),
    ("robot frame offset 1e308", lambda t: robot(t, _set("frames", [{"name": "f", "parent": "base_link",
                                                                      "xyz": [1e308, 0, 0]}])), 2,
     ("'frames[0].xyz[0]'", "length on the robot")),
    ("robot mujoco arm kv 1e308", lambda t: robot(t, _set("mujoco.arm.kv", 1e308)), 2,
     ("'mujoco.arm.kv'", "velocity servo gain", "got 1e+308")),
    ("robot mujoco timestep 1e-9", lambda t: robot(t, _set("mujoco.timestep", 1e-9)), 2,
     ("'mujoco.timestep'", "time step [s] from 1e-06 to 1")),
    ("URDF link mass 1e308", lambda t: robot(t, _set("urdf", "youbot.urdf"),
                                             lambda u: u.replace('<mass value="22.0"/>', '<mass value="1e308"/>')), 2,
     ("youbot.urdf", "link 'base_link' inertial mass", "link mass [kg] from 0 to 10000")),
    ("URDF joint velocity 1e9", lambda t: robot(t, _set("urdf", "youbot.urdf"),
                                                lambda u: u.replace('velocity="1.5707963267948966"', 'velocity="1e9"', 1)),
     2, ("youbot.urdf", "joint 'arm_joint_1' limit velocity", "URDF joint velocity limit [rad/s or m/s] from 0 to 10000")),
    ("URDF box size 1e308", lambda t: robot(t, _set("urdf", "youbot.urdf"),
                                            lambda u: u.replace('<box size="0.570 0.357 0.090"', '<box size="1e308 0.357 0.090"', 1)),
     2, ("youbot.urdf", "box size '1e308 0.357 0.090'", "length on the robot")),
    ("URDF box size negative", lambda t: robot(t, _set("urdf", "youbot.urdf"),
                                               lambda u: u.replace('<box size="0.570 0.357 0.090"', '<box size="-0.570 0.357 0.090"', 1)),
     2, ("youbot.urdf", "box size '-0.570 0.357 0.090'", "a size > 0 [m], got -0.570")),
    ("URDF cylinder length 1e308", lambda t: robot(t, _set("urdf", "youbot.urdf"),
                                                   lambda u: u.replace('radius="0.0475" length="0.05"', 'radius="0.0475" length="1e308"', 1)),
     2, ("youbot.urdf", "cylinder length '1e308'", "length on the robot")),
    ("URDF joint axis 1e308", lambda t: robot(t, _set("urdf", "youbot.urdf"),
                                              lambda u: u.replace('<axis xyz="0 0 -1"', '<axis xyz="0 0 -1e308"', 1)),
     2, ("youbot.urdf", "joint 'arm_joint_1' axis xyz '0 0 -1e308'", "joint axis entry")),
    ("URDF joint axis zero", lambda t: robot(t, _set("urdf", "youbot.urdf"),
                                             lambda u: u.replace('<axis xyz="0 0 -1"', '<axis xyz="0 0 0"', 1)),
     2, ("youbot.urdf", "joint 'arm_joint_1' axis xyz '0 0 0'", "not all zero")),
    ("URDF colour 1e308", lambda t: robot(t, _set("urdf", "youbot.urdf"),
                                          lambda u: u.replace('rgba="1.0 0.55 0.0 1.0"', 'rgba="1.0 0.55 0.0 1e308"', 1)),
     2, ("youbot.urdf", "color rgba '1.0 0.55 0.0 1e308'", "a ratio from 0 to 1")),
    ("URDF origin 1e308", lambda t: robot(t, _set("urdf", "youbot.urdf"),
                                          lambda u: u.replace('<origin xyz="-0.002 0 0.130"', '<origin xyz="1e308 0 0.130"')),
     2, ("youbot.urdf", "origin xyz", "length on the robot")),
    ("URDF zero mass and inertia on MuJoCo", lambda t: _robot_run(t, lambda d: None, _zero_mass, "--sim", "mujoco"), 2,
     ("youbot.urdf", "link 'arm_link_5' has zero mass and inertia", "MuJoCo cannot simulate it", "<inertial>")),
    ("scene box center 1e308", lambda t: _scene(t, {"type": "box", "center": [1e308, 0, 0.5], "size": [1, 1, 1]}), 2,
     ("scene.yaml", "'obstacles[0].center[0]'", "position coordinate [m] from -1000 to 1000", "got 1e+308")),
    ("scene box size 1e308", lambda t: _scene(t, {"type": "box", "center": [1, 0, 0.5], "size": [1e308, 1e308, 1e308]}),
     2, ("scene.yaml", "'obstacles[0].size[0]'", "length or distance [m] from 0 to 1000")),
    ("scene yaw in degrees", lambda t: _scene(t, {"type": "box", "center": [1, 0, 0.5], "size": [1, 1, 1], "yaw": 90}),
     2, ("'obstacles[0].yaw'", "an angle [rad] from -6.28319 to 6.28319", "angles are in radians")),
    ("scene table height 1e308", lambda t: _scene(t, {"type": "table", "center": [1, 0], "size": [1, 1],
                                                      "height": 1e308, "leg_radius": 0.02}), 2,
     ("'obstacles[0].height'", "from 0 to 1000")),
    ("QP base_obstacles.sectors 1e12", lambda t: controller(t, _set("constraints.base_obstacles.sectors", 10**12)),
     2, ("'constraints.base_obstacles.sectors'", "integer <= 64", "got 1000000000000")),
    ("QP base_obstacles.memory (removed)", lambda t: controller(t, _set("constraints.base_obstacles.memory", 10)),
     2, ("'constraints.base_obstacles.memory'", "removed (issue 23)", "occupancy grid", "decay")),
    ("QP base_obstacles.max_gap (removed)", lambda t: controller(t, _set("constraints.base_obstacles.max_gap", 0.1)),
     2, ("'constraints.base_obstacles.max_gap'", "removed (issue 23)", "resolution")),
    ("QP base_obstacles.decay 1e12", lambda t: controller(t, _set("constraints.base_obstacles.decay", 1e12)),
     2, ("'constraints.base_obstacles.decay'", "duration [s]")),
    ("QP base_obstacles.window 0.5", lambda t: controller(t, _set("constraints.base_obstacles.window", 0.5)),
     2, ("'constraints.base_obstacles.window'", "expected a number >")),
    ("QP base_obstacles.d_i 1e308", lambda t: controller(t, _set("constraints.base_obstacles.d_i", 1e308)),
     2, ("'constraints.base_obstacles.d_i'", "length or distance [m] from 0 to 1000")),
    ("QP base_obstacles.xi 1e308", lambda t: controller(t, _set("constraints.base_obstacles.xi", 1e308)),
     2, ("'constraints.base_obstacles.xi'", "linear speed [m/s] from 0 to 10")),
    ("scene file empty", lambda t: (_w(t / "scene.yaml", ""), ["scan", str(t / "scene.yaml"), "--robot", "youbot",
                                    "--q", "0", "0", "0", "2.95", "1.13", "-2.55", "1.79", "2.92"])[1], 2,
     ("scene.yaml", "the file is empty", "obstacles: []")),
    ("QP posture gain 1e308", lambda t: controller(t, _set("tasks.2.gain", 1e308)), 2,
     ("qp_youbot.yaml", "'tasks[2].gain'", "feedback gain [1/s] from 0 to 1000", "got 1e+308")),
    ("QP task weight 1e308", lambda t: controller(t, _set("tasks.1.weight", 1e308)), 2,
     ("'tasks[1].weight'", "a weight from 0 to 1e+06")),
    ("QP Wx entry 1e308", lambda t: controller(t, _set("tasks.0.Wx", [1e308, 1, 1, 0, 0, 0])), 2,
     ("'tasks[0].Wx[0]'", "a weight from 0 to 1e+06")),
    ("QP arm damper xi 1e308", lambda t: controller(t, _set("constraints.arm_obstacles.xi", 1e308)), 2,
     ("'constraints.arm_obstacles.xi'", "linear speed [m/s] from 0 to 10")),
    ("baseline split d_high 1e308", lambda t: controller(t, _set("split.d_high", 1e308), "baseline_youbot.yaml"), 2,
     ("'split.d_high'", "from 0 to 1000")),
    ("experiment speed_cap 1e308", lambda t: run(t, _set("executor.speed_cap", 1e308)), 2,
     ("'executor.speed_cap'", "linear speed [m/s] from 0 to 10")),
    ("experiment start base yaw in degrees", lambda t: run(t, _set("start.base", [0.0, 0.0, 180.0])), 2,
     ("'start.base[2]'", "angles are in radians")),
    ("experiment slip additive 1e308", lambda t: run(t, _set("simulation.slip", {"additive": [1e308, 0, 0]})), 2,
     ("'simulation.slip.additive[0]'", "linear speed")),
    ("experiment actuator lag 1e308", lambda t: run(t, _set("simulation.actuator_lag", 1e308)), 2,
     ("'simulation.actuator_lag'", "duration [s] from 0 to 86400")),
    ("experiment dmp alpha_y 1e308", lambda t: run(t, _set("primitives.0.dmp.alpha_y", 1e308)), 2,
     ("'primitives[0].dmp.alpha_y'", "DMP gain")),
    ("experiment compare trials 1e9", lambda t: compare(t, _set("compare", {"trials": 10**9})), 2,
     ("'compare.trials'", "100000")),
    ("camera fps 1e9", lambda t: _record_yaml(t, "camera", _set("fps", 1e9)), 2,
     ("camera.yaml", "'fps'", "frequency [Hz] from 0 to 10000")),
    ("camera focal length 1e308", lambda t: _record_yaml(t, "camera", lambda d: d["K"][0].__setitem__(0, 1e308)), 2,
     ("camera.yaml", "'K[0]'", "image size or focal length [px]")),
    ("board marker length 1e308", lambda t: _record_yaml(t, "board", _set("marker_length", 1e308)), 2,
     ("board.yaml", "'marker_length'", "from 0 to 1000")),
    ("extrinsic position 1e308", lambda t: _record_yaml(t, "extrinsic", _set("T_base_camera.position", [1e308, 0, 0])),
     2, ("extrinsic.yaml", "'T_base_camera.position[0]'", "position coordinate")),
    ("demo timestamps 1e308", lambda t: _w(t / "d.yaml", "timestamps: [0, 1.0e+7, 2.0e+7]\npositions: [[0], [1], [2]]\n")
     or ["dmp", "learn", str(t / "d.yaml"), "-o", str(t / "out.yaml")], 2, ("d.yaml", "'timestamps[1]'", "time stamp")),
    ("primitive goal 1e308", lambda t: _edit(_primitive(t), t / "p.yaml",
                                             lambda d: d.update(goal=[1e308, 0.0], checksum="none")) and
     ["dmp", "roll", str(t / "p.yaml"), "-o", str(t / "out.csv")], 2,
     ("p.yaml", "'goal[0]'", "demonstration position", "got 1e+308")),
    ("robot fk --q 1e308", lambda t: ["robot", "fk", "youbot", "--q", "1e308", "0", "0", "2.95", "1.13", "-2.55",
                                      "1.79", "2.92"], 2,
     ("--q: base_x", "joint position [rad or m] from -1000 to 1000", "got 1e+308")),
    ("record --cutoff 1e9", lambda t: _record_yaml(t, "camera", lambda d: None) + ["--cutoff", "1e9"], 2,
     ("argument --cutoff", "frequency [Hz] from 0 to 10000")),
    ("record --max-jump 1e308", lambda t: _record_yaml(t, "camera", lambda d: None) + ["--max-jump", "1e308"], 2,
     ("argument --max-jump", "from 0 to 1000")),
    ("dmp roll --tau 0", lambda t: ["dmp", "roll", str(_primitive(t)), "-o", str(t / "out.csv"), "--tau", "0"], 2,
     ("argument --tau", "expected a number > 0, got 0")),
    ("dmp learn --dt 10", lambda t: _demo_yaml(t, [[0.0], [0.5], [1.0]]) + ["--dt", "10"], 2,
     ("argument --dt", "time step [s] from 1e-06 to 1", "got 10")),
    ("ros controller --rate 1e9", lambda t: ["ros", "controller", "--robot", "youbot", "--rate", "1e9"], 2,
     ("argument --rate", "frequency [Hz] from 0 to 10000")),
    # found by the search of issue 26 (its report lists every case tried)
    ("synth-demo --noise blur=1e9 (hung in the Gaussian blur)", lambda t: _synth(t, "blur=1e9"), 2,
     ("--noise 'blur=1e9'", "blur standard deviation [px] from 0 to 100")),
    ("synth-demo --noise jitter=1e9", lambda t: _synth(t, "jitter=1e9"), 2, ("--noise 'jitter=1e9'", "length")),
    ("synth-demo --noise jitter_rotation=1e9", lambda t: _synth(t, "jitter_rotation=1e9"), 2,
     ("angle in degrees [deg] from -360 to 360",)),
    ("synth-demo trajectory of random bytes", lambda t: _synth_trajectory(t, b"\xff\xfe" * 50), 2,
     ("traj.csv", "cannot read the file as UTF-8 text")),
    ("synth-demo trajectory position 1e308",
     lambda t: _synth_trajectory(t, b"t,x,y,z,qx,qy,qz,qw\n0,1e308,0,0.5,0,0,0,1\n0.1,0.5,0,0.5,0,0,0,1\n"), 2,
     ("traj.csv", "'line 2[1]'", "position coordinate")),
    ("run file status codes 9", lambda t: _run_file(t, lambda d: d.update(status=np.full_like(d["status"], 9))), 2,
     ("bad.npz", "'status'", "status codes [0, 1, 2]", "got [9]")),
    ("run file q_true as text", lambda t: _run_file(t, lambda d: d.update(q_true=d["q_true"].astype(str))), 2,
     ("bad.npz", "'q_true'", "numbers", "dtype <U")),
    ("extrinsic quaternion 1e308 (overflowed the normalisation)",
     lambda t: _record_yaml(t, "extrinsic", _set("T_base_camera.quaternion", [1e308, 0, 0, 1])), 2,
     ("extrinsic.yaml", "'T_base_camera.quaternion[0]'", "quaternion entry")),
    ("primitive weight 1e308 (rolled out to 1e301 m)",
     lambda t: _edit(_primitive(t), t / "p.yaml", lambda d: (d["weights"][0].__setitem__(0, 1e308),
                                                            d.update(checksum="none"))) and
     ["dmp", "roll", str(t / "p.yaml"), "-o", str(t / "out.csv")], 2,
     ("p.yaml", "'weights[0]'", "DMP forcing-term weight", "got 1e+308")),
    # item 6: a scan of the wrong last dimension
    ("run file scan_points of shape (S, 4, 3)",
     lambda t: _run_file(t, lambda d: d.update(scan_points=np.zeros((len(d["scan_t"]), 4, 3), np.float32))), 2,
     ("bad.npz", "'scan_points'", "(S, B, 2)", "got (")),
]

#: (id, make, words): inputs that are accepted, with a one-line warning naming what the command did on its own;
#: the command writes its output (exit status 0).
WARNING_ROWS: list[tuple[str, Callable[[Path], list[str]], tuple[str, ...]]] = [
    ("item 3: a URDF joint with velocity 0 is locked, and run says so",
     lambda t: _robot_run(t, lambda d: None, _locked_urdf),
     ("robot youbot: arm_joint_1 locked (velocity limit 0 in", "youbot.urdf", "no controller or simulator moves it")),
    ("item 5: a video cut at 38 %", lambda t: _record(t, _video(t, 0.38)),
     ("v.avi: the video ends after frame", "its header promises 30 frames", "cut short or damaged")),
    ("item 6: a run file of one tick", lambda t: _run_file(t, _one_tick),
     ("bad.npz: the run has one tick", "the robot standing still")),
    ("item 7: --sim mujoco with a robot YAML without mujoco:",
     lambda t: _robot_run(t, lambda d: d.pop("mujoco"), None, "--sim", "mujoco"),
     ("robot.yaml: no mujoco: section", "generic actuator defaults", "arm kv 20.0", "the URDF's effort limits")),
]


def _output(argv: list[str]) -> Path | None:
    """The output file of ``argv`` (``--out DIR``: its summary.csv), None for a command that writes none."""
    for flag in ("-o", "--out", "--html", "--save-states", "--record", "--truth", "--json"):
        if flag in argv and argv.index(flag) + 1 < len(argv) and not argv[argv.index(flag) + 1].startswith("-"):
            out = Path(argv[argv.index(flag) + 1])
            return out / "summary.csv" if flag == "--out" else out
    return None


@pytest.mark.parametrize(("make", "code", "words"), [r[1:] for r in ROWS], ids=[r[0] for r in ROWS])
def test_bad_input_is_one_line_naming_file_and_key(tmp_path, capfd, make, code, words):
    argv = make(tmp_path)
    out = _output(argv)
    try:
        if out is not None:
            out.parent.mkdir(parents=True, exist_ok=True)
            out.write_bytes(OLD)
    except OSError:  # the output is under a file: nothing to keep
        pass
    before = hashlib.sha256(out.read_bytes()).hexdigest() if out is not None and out.is_file() else None
    capfd.readouterr()
    try:
        rc = main(argv)
    except SystemExit as exc:  # argparse's usage errors
        rc = exc.code
    assert rc == code
    _, err = capfd.readouterr()
    assert err.startswith("wbqp: error: ") and err.count("\n") == 1, err
    for w in words:
        assert w in err, f"{w!r} not in {err!r}"
    if before is not None:
        assert hashlib.sha256(out.read_bytes()).hexdigest() == before
    if "--out" in argv and out is not None and out.parent.is_dir():
        assert not (out.parent / "runs").exists() or not any((out.parent / "runs").iterdir()), "a run was made"


@pytest.mark.parametrize(("make", "words"), [r[1:] for r in WARNING_ROWS], ids=[r[0] for r in WARNING_ROWS])
def test_accepted_input_warns_in_one_line(tmp_path, capfd, make, words):
    argv = make(tmp_path)
    out = _output(argv)
    out.write_bytes(OLD)
    capfd.readouterr()
    assert main(argv) == 0
    _, err = capfd.readouterr()
    lines = err.splitlines()
    assert lines and all(line.startswith("wbqp: warning: ") for line in lines), err
    assert any(all(w in line for w in words) for line in lines), f"{words} not in one line of {err!r}"
    assert out.read_bytes() != OLD  # the output was written
