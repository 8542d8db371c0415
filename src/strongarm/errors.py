"""strongarm's exception for bad input (imports nothing from strongarm)."""

from __future__ import annotations


class InputError(ValueError):
    """Bad input: a value of the wrong type, shape, sign or unit, an unknown name, a file
    that is not what it claims. The message names the quantity, where it came from and
    what was expected; the command line turns it into exit code 2."""
