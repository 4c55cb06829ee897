"""Controller configs: YAML -> resolver, by the config's ``type:`` key.

A controller YAML names its resolver type (``type: baseline``, ``type: qp``); the registry maps the type to a factory
``factory(node: wbqp.config.Node, robot: RobotModel) -> Resolver`` (``node`` is the whole YAML, ``type`` included).
Factories are registered as ``"module:function"`` strings so that a resolver's module is imported only when used::

    RESOLVER_TYPES = {"baseline": "wbqp.control.baseline:baseline_from_node",
                      "qp": "wbqp.control.qp:qp_from_node"}
    register_resolver("my_type", my_factory)      # a callable or a "module:function" string

Any controller YAML may hold a ``safety_filter:`` section (:mod:`wbqp.control.safety`): the resolver is then
wrapped by the filter, which projects its command onto the hard safety rows.

Controller names on the command line (``wbqp run ... --controller NAME``): ``baseline`` / ``qp`` (any registered type)
= the robot's default config of that type, ``wbqp/control/data/<type>_<robot>.yaml``; else a YAML path, else the
name of a shipped config (``baseline_youbot_production`` = ``wbqp/control/data/baseline_youbot_production.yaml``).
"""

from __future__ import annotations

import importlib
from collections.abc import Callable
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


def controller_path(name: str, robot_name: str) -> Path:
    """A ``--controller`` argument -> a YAML path: a registered type name gives the robot's default config."""
    if name in RESOLVER_TYPES:
        path = default_controller_path(name, robot_name)
        if not path.is_file():
            raise InputError(f"controller '{name}': robot {robot_name} has no default config ({path} is missing)")
        return path
    path = Path(name)
    if path.is_file():
        return path
    shipped = DATA_DIR / f"{name}.yaml"
    if shipped.is_file():
        return shipped
    raise InputError(f"controller '{name}': expected one of {sorted(RESOLVER_TYPES)}, a controller YAML file or the "
                     f"name of a shipped config ({', '.join(sorted(p.stem for p in DATA_DIR.glob('*.yaml')))})")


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
