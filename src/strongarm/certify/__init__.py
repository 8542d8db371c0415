"""The certifying layer: the independent checks every answer passes before it is called a success.

``verification`` (limits on a dense grid with refinement between samples, forward
simulation in windows, torques against ``pinocchio.rnea``, boundary conditions),
``clearance`` (exact-mesh distances on the dense grid and a motion bound between samples),
``geometric`` (tool lines and vias), ``violations`` (what stayed violated, for a failure's
explanation), ``payloadrange`` (a plan held for every mass of an interval) and ``tracking``
(a controller's feed-forward plus feedback with the payload off). Imports ``files/``,
``nlp/``, ``model/`` and the shared modules; the baselines, the display, the paths and the
planner use it.
"""
