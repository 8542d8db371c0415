"""The planning layer: ``solve`` and everything a plan goes through.

The planner (``planner``), its starts (``start``, ``multistart``) and seeds (``seeds``),
the result object (``result``), the independent re-check every result must pass
(``verification``) and the bounds it is compared with (``bounds``). Imports
``baselines/``, ``display/``, ``files/``, ``nlp/``, ``model/`` and the shared modules.
"""
