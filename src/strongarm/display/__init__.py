"""The display layer: figures, animations and the HTML report.

Reads results as documents through ``files/`` (so a saved JSON and a result object are
drawn alike); its HTML, CSS and JavaScript are package data in ``assets/``. Imports
``files/``, ``model/`` and the shared modules; never ``baselines/``, its sibling.
"""
