"""The experiment layer, above the control loop: experiment YAMLs parsed once into typed objects (``spec``), the
reference of a goal (``plan``), one run (``run``), comparisons and sweeps (``compare``,
``sweep``, their jobs and engines in ``batch/``) and what is read from the runs (``analysis/``: metrics, summary,
report, figures). The public names are re-exported lazily by :mod:`wbqp`.
"""
