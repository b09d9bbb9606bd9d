"""`python -m cagepipe <verb>`."""

import sys

from cagepipe.cli import main

sys.exit(main())
