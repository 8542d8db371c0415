"""The baselines layer: what a smooth plan is compared with.

Direct multiple shooting (``transcription``), the time-optimal (Bang-bang) trajectory
(``timeoptimal``), the least-effort bound (``effortbound``) and their on-disk cache
(``cache``). Imports ``files/``, ``nlp/``, ``model/`` and the shared modules; never
``display/``, its sibling.
"""
