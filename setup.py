"""The optional compiled kernel of the QP resolver's direct path (everything else is in pyproject.toml).

``optional=True``: without a C compiler or the Python headers the build goes on without it and wbqp uses the
pure-Python direct path (the same equations; ``wbqp.control.qp.kernel.available()`` says which one runs).
"""

import sys

from setuptools import Extension, setup

# -ffp-contract=off: no fused multiply-adds, so the kernel rounds like the Python path it mirrors
args = [] if sys.platform == "win32" else ["-O2", "-ffp-contract=off"]
setup(ext_modules=[Extension("wbqp.control.qp._kernel", ["wbqp/control/qp/_kernel.c"], optional=True,
                             extra_compile_args=args)])
