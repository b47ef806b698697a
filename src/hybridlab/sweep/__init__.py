"""Sweeps: a grid or a Monte Carlo over any parameters of a test, run in compiled batches.

A test file with a ``[sweep]`` table (:mod:`hybridlab.sweep.spec`) describes its members;
:func:`~hybridlab.sweep.runner.load_sweep` checks it, :func:`~hybridlab.sweep.plan.
plan_chunks` splits the members into chunks that fit the memory, an engine
(:mod:`hybridlab.sweep.engines`: this process, local processes, a Dask cluster) runs each
chunk as one batched run (:func:`~hybridlab.sweep.evaluate.evaluate`), the folder
(:mod:`hybridlab.sweep.store`) keeps every finished chunk so that a sweep resumes, and the
chunks are joined into one table (:mod:`hybridlab.sweep.table`), drawn by
:mod:`hybridlab.sweep.maps`. ``hybridlab sweep`` and ``hybridlab sweep-plot`` are the
commands (:mod:`hybridlab.commands.sweep`).
"""
