"""`python -m cagepipe <verb>`."""

import os
import signal
import sys


def _terminated_while_starting(signum: int, frame: object) -> None:
    print("cagepipe: terminated (SIGTERM)", file=sys.stderr)
    sys.exit(128 + signal.SIGTERM)


# SIGTERM while the CLI is still importing: one line and status 143 (main() installs its own)
signal.signal(signal.SIGTERM, _terminated_while_starting)

from cagepipe.cli import main  # noqa: E402

status = main()
if status in (128 + signal.SIGINT, 128 + signal.SIGTERM):
    # Interrupted: the outputs are already discarded, so end without the interpreter's
    # teardown. A signal that cut an import of numba short leaves state whose teardown ends
    # the process by SIGINT itself (seen as -2, not 130) after the one line.
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(status)
sys.exit(status)
