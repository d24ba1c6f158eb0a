"""The ``coop`` command that the wheel installs: the coop CLI itself (the
same clap command line as the ``coop`` binary, compiled into the extension),
so ``coop run ...`` and ``python -m coop run ...`` work after ``pip install``."""

from __future__ import annotations

import sys
from typing import List, Optional

from . import _coop


def main(argv: Optional[List[str]] = None) -> None:
    """Runs the CLI on ``argv`` (default: the command line) and exits with
    its code."""
    args = sys.argv[1:] if argv is None else argv
    sys.stdout.flush()
    sys.exit(_coop.cli(["coop", *args]))
