import os
import sys
import tempfile

sys.path.insert(0, os.path.dirname(__file__))
# Keep the time-optimal baseline cache of test runs out of the user's home.
os.environ["STRONGARM_CACHE"] = tempfile.mkdtemp(prefix="strongarm-test-cache-")
