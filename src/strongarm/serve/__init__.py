"""The planning service: warm answers over HTTP/JSON for any robot stack (issue 41).

``strongarm serve`` (:mod:`~strongarm.serve.command`) runs the routes of
:mod:`~strongarm.serve.app` (FastAPI + uvicorn, the ``strongarm[serve]`` extra) over a
fixed pool of worker processes (:mod:`~strongarm.serve.pool`, :mod:`~strongarm.serve.worker`)
that keep their worlds warm; :class:`~strongarm.serve.client.Client` (``sa.Client``,
standard library only) asks it. This layer sits beside ``cli/``: neither imports the other.
"""
