"""Print the MPEG-7 import speed (ms per file) and the random generator's (shapes per second).

Usage: .venv/bin/python benchmarks/shapes_import.py [MPEG7_DIR]
"""

import sys
import time
import warnings
from pathlib import Path

from cagepipe import shapes

folder = Path(sys.argv[1] if len(sys.argv) > 1 else "../shared/data/mpeg7")
start = time.perf_counter()
with warnings.catch_warnings():
    warnings.simplefilter("ignore")
    imported = shapes.mpeg7_set(folder, sample=None)
seconds = time.perf_counter() - start
files = imported.metadata["files"]
print(
    f"MPEG-7: {files} files in {seconds:.1f} s = {1e3 * seconds / files:.1f} ms/file, "
    f"{imported.metadata['n_skipped']} skipped, "
    f"{imported.metadata['touching_border']} touching the image frame"
)
start = time.perf_counter()
for group in "abc":
    shapes.random_set(group, 1000, seed=1)
seconds = time.perf_counter() - start
print(f"random: 3 x 1000 shapes in {seconds:.2f} s = {3000 / seconds:.0f} shapes/s")
