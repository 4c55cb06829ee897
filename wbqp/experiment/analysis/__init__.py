"""What a comparison reads from its run files: ``metrics`` (one run's numbers), ``summary`` (per-controller tables,
summary.csv / runs.csv), ``report`` (report.md, the printed table) and ``figures``. Nothing here runs a job (it
imports nothing from :mod:`wbqp.experiment.batch`)."""
