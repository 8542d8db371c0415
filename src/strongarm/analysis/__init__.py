"""The paper's two analyses (Gallant & Gosselin 2016, §3.2.4-3.3), resumable and parallel.

* :mod:`.first`: success rate, computation time and T relative to the time-optimal T
  for tasks T1..T4 and n = 2..10 splines (Fig. 4);
* :mod:`.second`: the lowest torque limits of Table 4 at which a feasible trajectory is
  found (Fig. 6), with random starts and with warm starts from the previous level;
* :mod:`.store`: the SQLite database (one row per optimisation) that makes runs
  resumable after an interruption;
* :mod:`.runner`: local worker processes or a Dask cluster;
* :mod:`.figures`: CSV tables and figures redrawn from the database alone;
* :mod:`.batch`: a folder of requests planned on the same workers, resumable, its index
  in :mod:`.batchindex` (``strongarm batch``, :func:`strongarm.solve_batch`).

Imports ``questions/``, ``planning/`` and everything below them; never ``cli/``.
"""

from .figures import plot_all
from .first import FirstConfig, run_first
from .second import SecondConfig, run_second
from .store import Store

__all__ = ["FirstConfig", "SecondConfig", "Store", "plot_all", "run_first", "run_second"]
