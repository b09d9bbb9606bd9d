# Every helper function and wildcard constraint of the workflow; other .smk files hold rules only.
import os
import shlex

RERUN_ENV = "" if config["rerun"] else "RERUN=off "


def grid_args():
    """The cagepipe C-space options of the configured grid."""
    g = config["grid"]
    return (
        f"--grid {g['nx_boxes']},{g['ny_boxes']},{g['ntheta_boxes']} "
        f"--extent {g['extent_mm']} --nb {g['n_b_boxes']}"
    )


def all_targets():
    """Files the default target asks for: every stage on the embedded defaults."""
    return []
