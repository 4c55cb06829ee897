"""Task-priority QP resolver (SPEC 5): :class:`QPResolver`, backends, YAML construction."""

from wbqp.control.qp.config import default_config_path, load_qp, qp_from_mapping, qp_from_node
from wbqp.control.qp.resolver import QPResolver

__all__ = ["QPResolver", "default_config_path", "load_qp", "qp_from_mapping", "qp_from_node"]
