"""``wbqp bench``: the QP resolver against its peers on one problem, interleaved in one process (docs/qp.md)."""
