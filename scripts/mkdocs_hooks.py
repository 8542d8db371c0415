"""MkDocs hooks of strongarm's manual (``make docs``; mkdocs.yml names this file).

* The home page is the README itself (``README.md`` at the repository's root, its
  ``docs/`` links made relative to the site), so the two never differ.
* ``<!-- HELP solve -->`` (or ``<!-- HELP analysis first -->``; ``<!-- HELP -->`` for the
  top level) in a page becomes the ``--help`` text that the installed code prints, 100
  columns wide, so each command page shows its options as they are.

Nothing here reaches the network.
"""

from __future__ import annotations

import argparse
import os
import re
from pathlib import Path

from mkdocs.structure.files import File

ROOT = Path(__file__).resolve().parent.parent
HELP = re.compile(r"<!-- HELP\s*([a-z ]*?)\s*-->")


def on_files(files, config):
    """Add the README as the site's index.md."""
    text = (ROOT / "README.md").read_text(encoding="utf-8").replace("](docs/", "](")
    files.append(File.generated(config, "index.md", content=text))
    return files


def _help(words: list[str]) -> str:
    os.environ["COLUMNS"] = "102"  # argparse wraps at COLUMNS - 2
    from strongarm.cli import build_parser

    parser = build_parser()
    for word in words:
        sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
        parser = sub.choices[word]
    return parser.format_help()


def on_page_markdown(markdown, page, config, files):
    """Replace each HELP marker by the command's --help text."""
    return HELP.sub(lambda m: "```text\n" + _help(m.group(1).split()).rstrip() + "\n```",
                    markdown)
