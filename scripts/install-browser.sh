#!/usr/bin/env bash
# Install the headless browser used by tests/display/test_view.py (Debian's chromium package).
# Idempotent: does nothing when /usr/bin/chromium already exists. Needs root (apt-get).
# The Python side (playwright, pillow) comes from the "test" extra in pyproject.toml;
# playwright's own browser download (`playwright install`) is never used.
set -u

CHROMIUM=/usr/bin/chromium

if [ -x "$CHROMIUM" ]; then
    echo "install-browser: $CHROMIUM already present ($("$CHROMIUM" --version 2>/dev/null || echo 'version unknown'))"
    exit 0
fi

if ! command -v apt-get >/dev/null 2>&1; then
    echo "install-browser: ERROR: $CHROMIUM is missing and apt-get is not available;" \
         "install Debian's 'chromium' package by hand" >&2
    exit 1
fi

SUDO=""
if [ "$(id -u)" -ne 0 ]; then
    if command -v sudo >/dev/null 2>&1; then
        SUDO="sudo"
    else
        echo "install-browser: ERROR: need root (or sudo) to apt-get install chromium" >&2
        exit 1
    fi
fi

echo "install-browser: installing Debian's chromium package ..."
if ! $SUDO apt-get update -qq; then
    echo "install-browser: ERROR: 'apt-get update' failed; cannot install chromium" >&2
    exit 1
fi
if ! $SUDO env DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium >/dev/null; then
    echo "install-browser: ERROR: 'apt-get install chromium' failed; the browser tests" \
         "(tests/display/test_view.py) will fail under CI and be skipped elsewhere" >&2
    exit 1
fi
if [ ! -x "$CHROMIUM" ]; then
    echo "install-browser: ERROR: chromium installed but $CHROMIUM not found" >&2
    exit 1
fi
echo "install-browser: installed $("$CHROMIUM" --version 2>/dev/null || echo chromium)"
