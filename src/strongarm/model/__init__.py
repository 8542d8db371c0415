"""The model layer: what the arm is and what it is asked to do.

Robots (``robots/``: the interface, the built-in planar arms, URDF arms, payloads), the
task (boundary positions and velocities), the actuator limits, the request
(``request.py``: the frozen statement of a problem every question takes), the cubic-spline
basis and the paper's reference data. Imports only the shared modules (``errors``,
``defaults``, ``progress``, ``_pool``).
"""
