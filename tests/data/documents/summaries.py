"""Print the command line's summaries of the fixtures here (summaries.txt was printed by
this at commit 9bcb4e6, whose printer was strongarm.cli.solve; tests/test_documents.py
checks that today's printer, strongarm.cli.summary, prints the same)."""

import glob
import json
import os
from types import SimpleNamespace

try:
    from strongarm.cli import summary as printer
except ImportError:  # 9bcb4e6
    from strongarm.cli import solve as printer

HERE = os.path.dirname(os.path.abspath(__file__))


def summaries() -> str:
    """The summary of every trajectory fixture and the lines of every payload one."""
    out = []
    for f in sorted(glob.glob(os.path.join(HERE, "trajectory_*.json"))):
        d = json.load(open(f))
        res = SimpleNamespace(success=d["success"], message=d["message"])
        out.append(f"== tests/data/documents/{os.path.basename(f)}\n" + printer.summary(res, d))
        out += printer.robustness_lines(d, "", 18)
        out += printer.scene_lines(d)
    for f in sorted(glob.glob(os.path.join(HERE, "payload*.json"))):
        d = json.load(open(f))
        out.append(f"== tests/data/documents/{os.path.basename(f)}")
        out += printer.scene_lines(d)
        out += printer.robustness_lines(d, "", 18)
    return "\n".join(out) + "\n"


if __name__ == "__main__":
    print(summaries(), end="")
