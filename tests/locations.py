"""Where the tests' files are, for test modules at any depth below tests/ (each used to
build these from its own ``__file__``, which broke when tests/ came to mirror the package)."""

from pathlib import Path

TESTS = Path(__file__).resolve().parent  # tests/: the helper modules and scene_meshes.py
ROOT = TESTS.parent  # the repository: README.md, docs/, src/
DATA = TESTS / "data"  # the committed fixtures
EXAMPLES = ROOT / "examples"
