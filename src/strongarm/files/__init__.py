"""The files layer: what strongarm reads and writes.

Specs (``spec``: TOML), result documents (``results``: the JSON schema, read back with
every number checked) and atomic writes (``atomic``: no partial file on error or
interrupt). Imports ``model/`` and the shared modules, nothing that plans.
"""
