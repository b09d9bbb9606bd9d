"""`python -m cagepipe <verb>`."""

import os
import signal
import sys

_SIGNALS = (signal.SIGINT, signal.SIGTERM)


def _signalled_while_starting(signum: int, frame: object) -> None:
    """SIGINT or SIGTERM while the CLI is still importing: one line, 130 or 143, no traceback
    (nothing has been written yet, so nothing to discard)."""
    word = "interrupted (SIGINT)" if signum == signal.SIGINT else "terminated (SIGTERM)"
    print(f"cagepipe: {word}", file=sys.stderr)
    sys.stderr.flush()
    os._exit(128 + signum)


for _signum in _SIGNALS:
    signal.signal(_signum, _signalled_while_starting)

from cagepipe.cli import main  # noqa: E402

signal.signal(signal.SIGINT, signal.default_int_handler)  # main() sets SIGTERM's own handler
status = main()
if status in (128 + signal.SIGINT, 128 + signal.SIGTERM):
    # Interrupted: the outputs are already discarded, so end without the interpreter's
    # teardown. A signal that cut an import of numba short leaves state whose teardown ends
    # the process by SIGINT itself (seen as -2, not 130) after the one line.
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(status)
for _signum in _SIGNALS:
    # the verb has ended and its outputs are committed: a signal now would only turn a
    # finished run into a traceback or a signal status during the interpreter's teardown
    signal.signal(_signum, signal.SIG_IGN)
sys.exit(status)
