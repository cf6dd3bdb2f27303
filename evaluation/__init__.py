"""Batch evaluation: success rates of the analogy (and, later, baselines) over suites of scenes.

This package sits above ``analogy``, ``knowledge``, ``sim`` and ``pipeline``
(it runs the same pipeline as ``analogy solve`` on every scene) and is split
by job:

- :mod:`evaluation.suite`      which task files a suite holds
- :mod:`evaluation.modes`      which examples each scene is solved with (kb, leave-one-out, single)
- :mod:`evaluation.scenejob`   one scene: load, solve, verify, record
- :mod:`evaluation.executors`  this process, worker processes, or a Dask cluster
- :mod:`evaluation.batch`      :func:`evaluate`, which puts them together
- :mod:`evaluation.records`    the results and their rates (no pybullet, no knowledge base)
- :mod:`evaluation.stats`      Wilson score intervals
- :mod:`evaluation.formats`    terminal table, JSON, CSV, Markdown; :mod:`evaluation.plot` the PNG

Importing :mod:`evaluation.records`, :mod:`evaluation.stats` or
:mod:`evaluation.formats` loads no pybullet; a verified run loads it in the
process that simulates.
"""

from __future__ import annotations

from .batch import evaluate
from .records import Evaluation, OpResult, SceneResult
from .stats import Rate, wilson_interval

__all__ = ["Evaluation", "OpResult", "Rate", "SceneResult", "evaluate", "wilson_interval"]
