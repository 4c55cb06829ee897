"""The files a comparison reads, as data that travels with its jobs.

A :class:`Sources` holds the parsed experiment YAML, its scene file, its robot YAML and URDF (when ``robot:`` is a
YAML path rather than a built-in name) and every controller YAML, plus the driver's paths of those files.
:meth:`Sources.materialize` writes them into a folder with a fixed layout and the experiment's file references
(``scene:``, ``robot:``, the robot's ``urdf:``, ``localisation.map`` and its ``image:``) rewritten into that folder::

    ROOT/<experiment file name>           the experiment YAML (its stem stays the default experiment name)
    ROOT/scene/<scene file name>          the scene, when the experiment names a scene file
    ROOT/robot/<robot YAML>, <URDF>       a robot given by YAML (package_dirs become the driver's absolute paths)
    ROOT/map/<map YAML>, <image>          the map file of ``localisation.map`` (a nav2 map_server YAML + image)
    ROOT/controllers/<label>.yaml         one per controller, named by its label (its column in the tables);
                                          the experiment's ``controllers:`` lists these files

The Ray engine ships one Sources with the tasks (``ray.put`` once) and each worker process materializes it into a
temporary folder of its own, so the workers depend neither on the driver's working directory nor on its file
system (the run files travel back as bytes). The sweep (:mod:`wbqp.experiment.sweep`) edits the YAML data of a
Sources and materializes each grid point into its output folder.
"""

from __future__ import annotations

import copy
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from wbqp.config import load_yaml


@dataclass
class Materialized:
    """Where :meth:`Sources.materialize` put the files: the experiment YAML and label -> controller YAML."""

    experiment: Path
    controllers: dict[str, Path]


@dataclass
class Sources:
    """Everything a comparison's runs read (module doc); YAML documents as parsed data, the URDF as bytes."""

    experiment_file: str
    experiment: dict[str, Any]
    controllers: dict[str, dict[str, Any]]
    controller_files: dict[str, str]
    scene_file: str | None = None
    scene: dict[str, Any] | None = None
    robot_file: str | None = None
    robot: dict[str, Any] | None = None
    urdf_name: str | None = None
    urdf: bytes | None = field(default=None, repr=False)
    map_file: str | None = None
    map: dict[str, Any] | None = None
    map_image_name: str | None = None
    map_image: bytes | None = field(default=None, repr=False)

    @classmethod
    def read(cls, experiment_path: str | Path, controller_files: dict[str, str]) -> Sources:
        """Read the experiment at ``experiment_path`` (already validated by the driver's load) and the controller
        YAMLs ``label -> path``."""
        path = Path(experiment_path).resolve()
        node = load_yaml(path)
        src = cls(str(path), copy.deepcopy(node.data),
                  {label: copy.deepcopy(load_yaml(p).data) for label, p in controller_files.items()},
                  {label: str(Path(p).resolve()) for label, p in controller_files.items()})
        if isinstance(node.raw("scene", None), str):
            scene = node.path_value("scene").resolve()
            src.scene_file, src.scene = str(scene), copy.deepcopy(load_yaml(scene).data)
        robot = node.raw("robot", None)
        if isinstance(robot, str) and robot.endswith((".yaml", ".yml")):
            rnode = load_yaml(node.path_value("robot").resolve())
            src.robot_file, src.robot = str(rnode.file), copy.deepcopy(rnode.data)
            if isinstance(rnode.raw("urdf", None), str):
                urdf = rnode.path_value("urdf")
                src.urdf_name, src.urdf = urdf.name, urdf.read_bytes()
        loc = node.raw("localisation", None)
        if isinstance(loc, dict) and isinstance(loc.get("map"), str):
            mnode = load_yaml(node.child("localisation").path_value("map").resolve())
            src.map_file, src.map = str(mnode.file), copy.deepcopy(mnode.data)
            image = mnode.path_value("image")
            src.map_image_name, src.map_image = image.name, image.read_bytes()
        return src

    def materialize(self, root: str | Path) -> Materialized:
        """Write the files into ``root`` (module doc's layout); returns their paths."""
        root = Path(root)
        exp = copy.deepcopy(self.experiment)
        if self.scene is not None:
            name = Path(str(self.scene_file)).name
            _dump(root / "scene" / name, self.scene)
            exp["scene"] = f"scene/{name}"
        if self.robot is not None:
            robot = copy.deepcopy(self.robot)
            base = Path(str(self.robot_file)).parent
            if self.urdf is not None and self.urdf_name is not None:
                (root / "robot").mkdir(parents=True, exist_ok=True)
                (root / "robot" / self.urdf_name).write_bytes(self.urdf)
                robot["urdf"] = self.urdf_name
            if isinstance(robot.get("package_dirs"), list):
                robot["package_dirs"] = [str((base / p).resolve()) for p in robot["package_dirs"]]
            name = Path(str(self.robot_file)).name
            _dump(root / "robot" / name, robot)
            exp["robot"] = f"robot/{name}"
        if self.map is not None and self.map_image is not None and self.map_image_name is not None:
            (root / "map").mkdir(parents=True, exist_ok=True)
            (root / "map" / self.map_image_name).write_bytes(self.map_image)
            name = Path(str(self.map_file)).name
            _dump(root / "map" / name, {**self.map, "image": self.map_image_name})
            exp["localisation"] = {**exp["localisation"], "map": f"map/{name}"}
        exp["controllers"] = [f"controllers/{label}.yaml" for label in self.controllers]
        experiment = root / Path(self.experiment_file).name
        _dump(experiment, exp)
        controllers = {}
        for label, data in self.controllers.items():
            controllers[label] = root / "controllers" / f"{label}.yaml"
            _dump(controllers[label], data)
        return Materialized(experiment, controllers)


def _dump(path: Path, data: dict[str, Any]) -> None:
    """Write ``data`` as YAML (floats in repr form, so every value reads back exactly)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(yaml.safe_dump(data, sort_keys=False, width=120), encoding="utf-8")
