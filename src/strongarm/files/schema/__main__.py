"""``python -m strongarm.files.schema [DIR]``: write the JSON Schema of every result
format to ``DIR/NAME.json`` (default ``docs/schema``; tests/files/test_documents.py checks that
the published ones are up to date)."""

import sys

from . import write_schemas

if __name__ == "__main__":
    for path in write_schemas(sys.argv[1] if len(sys.argv) > 1 else "docs/schema"):
        print(path)
