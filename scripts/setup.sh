#!/usr/bin/env bash
# Create the virtualenv and install strongarm with its test and service (serve) dependencies; install the
# headless browser the report test uses (Debian's chromium) when it is missing.
set -euo pipefail
venv=${1:-.venv}
python3 -m venv "$venv"
"$venv/bin/pip" install -q --upgrade pip
"$venv/bin/pip" install -q -e '.[test,serve]'
# the compiled geometry extension (once, about 20 s; else the first request would build it)
"$venv/bin/python" -m strongarm._native || echo "warning: the geometry extension could not be built; strongarm uses its Python queries (slower)"
if [ -f scripts/install-browser.sh ]; then
  bash scripts/install-browser.sh || echo "warning: chromium could not be installed; the browser test will fail under CI"
fi
