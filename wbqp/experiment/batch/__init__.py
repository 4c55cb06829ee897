"""The jobs of a comparison or sweep and the engines that run them: ``jobs`` (a job's name, seed, run file or
failure record; one job in this process), ``runner`` (the resumable sweep over the local process pool, the progress
bar), ``ray_engine`` (the same jobs as Ray tasks) and ``sources`` (an experiment's files as data, for workers)."""
