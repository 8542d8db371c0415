"""The planning layer: ``solve`` and everything a request goes through.

The planner (``planner``; ``anytime`` in a scene, ``walk`` down the torque levels), its
starts (``start``, ``multistart``) and seeds (``seeds``), the budget, the result object
(``result``, ``document``) and the bounds a failure is compared with (``bounds``). The
checks every result passes live in ``certify/``, the joint paths in ``paths/``. Imports
``paths/``, ``baselines/``, ``display/``, ``certify/``, ``files/``, ``nlp/``, ``model/`` and
the shared modules.
"""
