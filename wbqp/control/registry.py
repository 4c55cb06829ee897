"""Controller configs: YAML -> resolver, by the config's ``type:`` key.

A controller YAML names its resolver type (``type: baseline``, ``type: qp``); the registry maps the type to a factory
``factory(node: wbqp.config.Node, robot: RobotModel) -> Resolver`` (``node`` is the whole YAML, ``type`` included).
Factories are registered as ``"module:function"`` strings so that a resolver's module is imported only when used::

    RESOLVER_TYPES = {"baseline": "wbqp.control.baseline:baseline_from_node",
                      "qp": "wbqp.control.qp:qp_from_node"}
    register_resolver("my_type", my_factory)      # a callable or a "module:function" string

Any controller YAML may hold a ``safety_filter:`` section (:mod:`wbqp.control.safety`): the resolver is then
wrapped by the filter, which projects its command onto the hard safety rows.

Controller names (``wbqp run ... --controller NAME``, ``wbqp compare``, ``wbqp ros controller``, the Python API) go
through one rule, :func:`controller_path`: ``baseline`` / ``qp`` (any registered type) = the experiment's own config
of that type when its ``controllers:`` list names exactly one, else the robot's default config of that type,
``wbqp/control/data/<type>_<robot>.yaml``; else a YAML path (from the current folder, then the experiment's), else
the name of a shipped config (``baseline_youbot_production`` = ``wbqp/control/data/baseline_youbot_production.yaml``).
"""

from __future__ import annotations

import importlib
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from wbqp.config import Node, load_yaml
from wbqp.errors import ConfigError, InputError

DATA_DIR = Path(__file__).resolve().parent / "data"

RESOLVER_TYPES: dict[str, str | Callable[[Node, Any], Any]] = {
    "baseline": "wbqp.control.baseline:baseline_from_node",
    "qp": "wbqp.control.qp:qp_from_node",
}


def register_resolver(type_name: str, factory: str | Callable[[Node, Any], Any]) -> None:
    """Make ``type: <type_name>`` controller YAMLs build with ``factory`` (callable or ``"module:function"``)."""
    RESOLVER_TYPES[type_name] = factory


def _factory(type_name: str, node: Node) -> Callable[[Node, Any], Any]:
    if type_name not in RESOLVER_TYPES:
        raise node.error("type", f"expected one of {sorted(RESOLVER_TYPES)}, got {type_name!r}")
    factory = RESOLVER_TYPES[type_name]
    if isinstance(factory, str):
        module, _, func = factory.partition(":")
        try:
            factory = getattr(importlib.import_module(module), func)
        except (ImportError, AttributeError) as exc:
            raise node.error("type", f"resolver type {type_name!r} is not available in this build ({exc})") from None
    return factory


def default_controller_path(type_name: str, robot_name: str) -> Path:
    """``wbqp/control/data/<type>_<robot>.yaml``."""
    return DATA_DIR / f"{type_name}_{robot_name}.yaml"


def controller_path(name: str, robot_name: str, controllers: Sequence[str] = (),
                    folder: str | Path | None = None) -> Path:
    """A controller name -> its YAML (an absolute path), for an experiment whose ``controllers:`` list is
    ``controllers`` and whose YAML lies in ``folder`` (none: no experiment). A registered type name (``qp``) that the
    list does not hold itself is the experiment's own config of that type when the list names exactly one (e.g. the
    base-locked QP of an arm-only experiment), else the robot's default config of that type. Other names are YAML
    paths (tried from the current folder, then from ``folder``) or shipped config names."""
    if name in RESOLVER_TYPES and name not in controllers:
        own = [p for p in (_listed_file(c, folder) for c in controllers) if p is not None and _yaml_type(p) == name]
        if len(own) == 1:
            return own[0]
    listed = _listed_file(name, folder)
    if listed is not None:
        return listed
    if name in RESOLVER_TYPES:
        path = default_controller_path(name, robot_name)
        if not path.is_file():
            raise InputError(f"controller '{name}': robot {robot_name} has no default config ({path} is missing)")
        return path.resolve()
    shipped = DATA_DIR / f"{name}.yaml"
    if shipped.is_file():
        return shipped.resolve()
    raise InputError(f"controller '{name}': expected one of {sorted(RESOLVER_TYPES)}, a controller YAML file or the "
                     f"name of a shipped config ({', '.join(sorted(p.stem for p in DATA_DIR.glob('*.yaml')))})")


def _listed_file(name: str, folder: str | Path | None) -> Path | None:
    """The YAML file a controller name names (current folder first, then ``folder``), or None for a type name,
    a shipped config name or a missing file."""
    if name in RESOLVER_TYPES:
        return None
    for p in (Path(name), *((Path(folder) / name,) if folder is not None else ())):
        if p.is_file():
            return p.resolve()
    return None


def _yaml_type(path: Path) -> str | None:
    """The ``type:`` of a controller YAML, None when it has none (the registry reports that when it is loaded)."""
    node = load_yaml(path)
    return node.string("type") if "type" in node else None


def build_resolver(node: Node, robot) -> Any:
    """The resolver a controller mapping describes (its ``type:`` picks the factory), for ``robot``; with a
    ``safety_filter`` section, wrapped by the filter (:mod:`wbqp.control.safety`; the section is not the
    factory's)."""
    from wbqp.control.safety import SECTION, wrap_from_node

    type_name = node.string("type")
    if "robot" in node and node.string("robot") != robot.name:
        raise ConfigError(node.file, "robot", f"a config for robot {robot.name!r}, got {node.string('robot')!r}")
    inner = node
    if SECTION in node:
        inner = Node({k: v for k, v in node.data.items() if k != SECTION}, node.file, node.path)
    return wrap_from_node(_factory(type_name, inner)(inner, robot), node, robot)


def load_controller(path: str | Path, robot) -> tuple[Any, Node]:
    """Build the resolver a controller YAML describes, for ``robot``. Returns (resolver, the YAML's root node)."""
    node = load_yaml(path)
    return build_resolver(node, robot), node
