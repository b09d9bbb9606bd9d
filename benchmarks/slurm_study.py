"""Wall time of the one-node SLURM's start and of the small study through the SLURM executor.

Prints the seconds of `scripts/slurm-local.sh start` (from stopped; packages already installed,
unless --cold removes them first), of the small study (target `study`,
tests/configs/study-small.yaml) run locally with --cores 2 and through `--executor slurm`, the
number of SLURM jobs, and the load average around the runs (the machine may be shared). As root;
--cold runs `apt-get purge` on the SLURM and munge packages, so use it on a throw-away machine only.

    .venv/bin/python benchmarks/slurm_study.py [--cold]
"""

from __future__ import annotations

import argparse
import os
import re
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
SLURM_LOCAL = REPO / "scripts" / "slurm-local.sh"
PACKAGES = "slurm-wlm slurmctld slurmd slurm-client slurm-wlm-basic-plugins munge libmunge2"
SLURM_OPTIONS = [
    "--executor",
    "slurm",
    "--workflow-profile",
    str(REPO / "workflow" / "profiles" / "slurm"),
    "--slurm-status-command",
    "squeue",
    "--slurm-init-seconds-before-status-checks",
    "2",
    "--seconds-between-status-checks",
    "2",
]


def timed(command, **kwargs):
    """Seconds ``command`` took; its output."""
    start = time.perf_counter()
    done = subprocess.run(command, check=True, capture_output=True, text=True, **kwargs)
    return time.perf_counter() - start, done.stdout + done.stderr


def small_study(workdir, options):
    """Seconds of the small study in a fresh ``workdir``; snakemake's log."""
    workdir.mkdir()
    (workdir / "workflow").symlink_to(REPO / "workflow")
    env = {**os.environ, "PATH": f"{Path(sys.executable).parent}:{os.environ['PATH']}"}
    command = [
        str(Path(sys.executable).with_name("snakemake")),
        "--snakefile",
        str(REPO / "Snakefile"),
        "--configfile",
        str(REPO / "tests" / "configs" / "study-small.yaml"),
        *options,
        "study",
    ]
    return timed(command, cwd=workdir, env=env)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cold", action="store_true", help="purge the packages before start")
    args = parser.parse_args()
    subprocess.run([SLURM_LOCAL, "stop"], check=True, capture_output=True)
    if args.cold:
        subprocess.run(f"apt-get purge -y -qq {PACKAGES} && apt-get clean", shell=True, check=True)
    seconds, _ = timed([SLURM_LOCAL, "start"])
    print(
        f"slurm-local.sh start ({'cold: apt-get install' if args.cold else 'warm'}): "
        f"{seconds:.1f} s"
    )
    print(f"load average before runs: {os.getloadavg()[0]:.1f}")
    with tempfile.TemporaryDirectory() as tmp:
        local_s, _ = small_study(Path(tmp) / "local", ["--cores", "2"])
        print(f"small study, local --cores 2: {local_s:.1f} s")
        slurm_s, log = small_study(Path(tmp) / "slurm", SLURM_OPTIONS)
        jobs = len(re.findall(r"has been submitted with SLURM jobid", log))
        print(f"small study, --executor slurm: {slurm_s:.1f} s ({jobs} sbatch jobs)")
    print(f"load average after runs: {os.getloadavg()[0]:.1f}")


if __name__ == "__main__":
    main()
