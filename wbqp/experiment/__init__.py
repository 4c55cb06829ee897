"""The experiment layer, above the control loop: experiment YAMLs parsed once into typed objects (``spec``), the
reference of a goal (``plan``), one run (``run``), metrics, comparisons, sweeps, reports
and figures. The public names are re-exported lazily by :mod:`wbqp`.
"""
