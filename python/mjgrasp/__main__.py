"""The mjgrasp command line from the Python package: ``python -m mjgrasp eval …`` and the
``mjgrasp`` console script run the same command line as the ``mjgrasp`` binary (the engine's
``mjgrasp::cli``), with the same records and exit status; decompositions run in
``python -m mjgrasp._worker`` children."""

import signal
import sys

from mjgrasp import _native


def main() -> int:
    # Ctrl-C ends the command as it ends the binary: the engine does not look at Python's signals.
    signal.signal(signal.SIGINT, signal.SIG_DFL)
    return _native.cli(["mjgrasp", *sys.argv[1:]], [sys.executable, "-m", "mjgrasp._worker"])


if __name__ == "__main__":
    sys.exit(main())
