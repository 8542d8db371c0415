import os
import sys
import tempfile

# tests/ mirrors src/strongarm/ (model/, nlp/constraints/, ...; hostile/ gathers the
# hostile-input tests by surface). The helper modules (locations, paper_cases,
# mesh_reference, affine_reference, scene_meshes) stay here, importable from every folder.
# No __init__.py anywhere: pytest's default prepend import mode imports each test module
# by its basename, so test file names must be unique across the folders.
sys.path.insert(0, os.path.dirname(__file__))
# Keep the time-optimal baseline cache of test runs out of the user's home.
os.environ["STRONGARM_CACHE"] = tempfile.mkdtemp(prefix="strongarm-test-cache-")
