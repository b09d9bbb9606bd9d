"""Paths the tests read: the repository, its test data and the shared data beside it.

The shared data (MPEG-7 silhouettes, Katana URDFs) lies in ``../shared`` next to the
repository; ``CAGEPIPE_SHARED`` points elsewhere. Tests that need it skip when it is absent.
"""

from __future__ import annotations

import os
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
DATA = REPO / "tests" / "data"
SHARED = Path(os.environ.get("CAGEPIPE_SHARED", REPO.parent / "shared"))
MPEG7 = SHARED / "data" / "mpeg7"
KATANA_URDF = SHARED / "data" / "katana" / "katana_450_6m90a.urdf"
