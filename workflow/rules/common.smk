# Every helper function and wildcard constraint of the workflow; other .smk files hold rules only.
import json
import os
import shlex

from snakemake.exceptions import WorkflowError

from cagepipe.robustness.objects import object_ids

RERUN_ENV = "" if config["rerun"] else "RERUN=off "


def stage_options(*sections):
    """The named config sections as one JSON object: a stage's `--options` (flags override)."""
    return json.dumps({name: config[name] for name in sections}, sort_keys=True)


def rerun_arg(wildcards, output):
    """`--rerun` with the rule's Rerun log (output `rrd`), when Rerun logging is on."""
    return f"--rerun {output.rrd}" if "rrd" in output.keys() else ""


def outputs_with_rerun(stage, **files):
    """A rule's named outputs, plus `rrd` = results/rerun/{stage}/{capture or item}.rrd when
    Rerun logging is on (the log is a second output of the same job)."""
    if config["rerun"]:
        key = "{item}" if "{item}" in next(iter(files.values())) else "{capture}"
        files["rrd"] = f"results/rerun/{stage}/{key}.rrd"
    return files


def all_targets():
    """Files the default target asks for: every stage on the embedded defaults."""
    return [
        *shapes_targets(),
        *study_targets(),
        *sweep_targets(),
        *capture_targets(),
        *plan_targets(),
        "results/study/claims.md",
        *replay_targets(),
        *robustness_targets(),
    ]


# --- shapes and the formation study ------------------------------------

SHAPE_SETS = ["random_a", "random_b", "random_c", "mpeg7"]


wildcard_constraints:
    group="[abc]",
    shape_set="random_[abc]|mpeg7",
    shard=r"\d+",
    chunk=r"\d+",
    design=r"basic|h\d+(\.\d+)?",
    capture=r"[A-Za-z0-9_.\-]+",
    item=r"(demo-|random_[abc]-|mpeg7_)[A-Za-z0-9_]+",


def repo_path(path):
    """`path` as given when absolute, else relative to the Snakefile's folder."""
    return path if os.path.isabs(path) else os.path.normpath(os.path.join(workflow.basedir, path))


def mpeg7_images():
    """The MPEG-7 GIF folder: shapes.mpeg7_dir when it exists, else rule mpeg7_download's."""
    s = config["shapes"]
    folder = repo_path(s["mpeg7_dir"])
    if os.path.isdir(folder):
        return folder
    if not s["mpeg7_url"]:
        raise WorkflowError(
            f"MPEG-7 folder {folder} not found and shapes.mpeg7_url is null: put the 1400 "
            "CE-Shape-1 GIFs in a folder and set shapes.mpeg7_dir to it"
        )
    return "resources/mpeg7"


def mpeg7_fetch_args():
    """Options of `cagepipe shapes fetch`: the archive URL and, when configured, its SHA-256."""
    s = config["shapes"]
    sha = f" --sha256 {s['mpeg7_sha256']}" if s["mpeg7_sha256"] else ""
    return f"--url {shlex.quote(s['mpeg7_url'])}{sha}"


def shape_set_size(shape_set):
    """Configured number of shapes of a set (MPEG-7 with --all: the 1400 files)."""
    s = config["shapes"]
    if shape_set == "mpeg7":
        return 1400 if s["mpeg7_all"] else s["mpeg7_shapes"]
    return s["random_shapes"]


def _shards(n_shapes, per_shard):
    return list(range(-(-n_shapes // per_shard)))


def study_shards(shape_set=None):
    """Shard files of one set's study (or of every set when none is named)."""
    per = config["study"]["shapes_per_shard"]
    sets = [shape_set] if shape_set else SHAPE_SETS
    return [
        f"results/study/{s}/{k}.parquet" for s in sets for k in _shards(shape_set_size(s), per)
    ]


def study_set_shards(wildcards):
    """Shard files of set {shape_set}'s study."""
    return study_shards(shape_set=wildcards.shape_set)


def sweep_shards(wildcards):
    """Shard files of the fine sweep, every set."""
    sw = config["study"]["sweep"]
    files = []
    for s in SHAPE_SETS:
        n = min(sw["shapes_per_set"], shape_set_size(s))
        files += [f"results/study/sweep/{s}/{k}.parquet" for k in _shards(n, sw["shapes_per_shard"])]
    return files


def sweep_full_shards(wildcards):
    """Shard files of the full sweep: every shape of every set."""
    per = config["study"]["sweep"]["full_shapes_per_shard"]
    return [
        f"results/study/sweep_full/{s}/{k}.parquet"
        for s in SHAPE_SETS
        for k in _shards(shape_set_size(s), per)
    ]


DESIGN_FOLDERS = {
    "study": "results/study",
    "sweep": "results/study/sweep",
    "sweep_full": "results/study/sweep_full",
}
"""The study's designs and their result folders: the basic design grid (+ squares), the sweep
on a sample, the sweep on every shape (target sweep_full, not in rule all)."""


def formation_args(design):
    """Options of `cagepipe study formations` for `design`: the study and shapes sections."""
    return f"--design {design} --options {shlex.quote(stage_options('study', 'shapes'))}"


def shard_args(design):
    """Options of `cagepipe study run` for a shard of `design`: study and grid sections."""
    return f"--design {design} --options {shlex.quote(stage_options('study', 'grid'))}"


def design_shards(design):
    """The shard files of `design` (every set), as an input (function)."""
    return {"study": study_shards(), "sweep": sweep_shards, "sweep_full": sweep_full_shards}[design]


def table_shapes(design):
    """Shape sets the tables of `design` read (the study's failure sizes; none for a sweep)."""
    return [f"results/shapes/{s}.parquet" for s in SHAPE_SETS] if design == "study" else []


def table_shapes_arg(wildcards, input):
    """`--shapes` with the tables' shape sets, when the design's tables read any."""
    return "--shapes " + " ".join(input.shapes) if input.shapes else ""


def certified_chunks():
    """Chunk files of the certified sample: every set x chunk of study.certify_per_chunk of
    its study.certify_per_set verdicts (a chunk past a set's caged verdicts is empty)."""
    st = config["study"]
    chunks = _shards(st["certify_per_set"], st["certify_per_chunk"])
    return [f"results/study/certified/{s}/{k}.parquet" for s in SHAPE_SETS for k in chunks]


def certified_designs():
    """Designs of target certified_design: the basic design and the rows
    study.certified_design.rows_h_mm ('h30')."""
    rows = config["study"]["certified_design"]["rows_h_mm"]
    return ["basic"] + [f"h{h:g}" for h in rows]


def certified_design_chunks():
    """Chunk files of the design-level certification: every set x design x chunk of
    study.certified_design.shapes_per_chunk of its shapes_per_set sampled shapes."""
    cd = config["study"]["certified_design"]
    return [
        f"results/study/certified_design/{s}/{d}/{k}.parquet"
        for s in SHAPE_SETS
        for d in certified_designs()
        for k in _shards(min(cd["shapes_per_set"], shape_set_size(s)), cd["shapes_per_chunk"])
    ]


def certified_design_input(wildcards):
    """Shards and formations a design chunk reads: the study's for the basic design, the full
    sweep's for a one-actuator row (every width at its h)."""
    if wildcards.design == "basic":
        return {"shards": study_shards(wildcards.shape_set),
                "formations": "results/study/formations.json"}
    per = config["study"]["sweep"]["full_shapes_per_shard"]
    shards = [f"results/study/sweep_full/{wildcards.shape_set}/{k}.parquet"
              for k in _shards(shape_set_size(wildcards.shape_set), per)]
    return {"shards": shards, "formations": "results/study/sweep_full/formations.json"}


def claims_inputs(design):
    """Input function of the extra inputs of a claims file: the certified sample's tables and
    the design-level rates for the full sweep's claims (the claims at full strength); none for
    the default run's."""
    extra = {}
    if design == "sweep_full":
        extra["certified"] = [
            f"results/study/certified/tables/{t}.parquet"
            for t in ("certified_shares", "certified_basic_rate")
        ]
        extra["certified_design"] = "results/study/certified_design/tables/certified_design_rate.parquet"
    return lambda wildcards: extra


def certified_tables_arg(wildcards, input):
    """`--certified-tables` (and `--certified-design-tables`) with the certified sample's (and
    the design-level) table folder, when a claims input."""
    args = []
    if "certified" in input.keys():
        args.append(f"--certified-tables {os.path.dirname(input.certified[0])}")
    if "certified_design" in input.keys():
        args.append(f"--certified-design-tables {os.path.dirname(input.certified_design)}")
    return " ".join(args)


def shapes_targets():
    """Outputs of target `shapes`: the four sets (parquet + jsonl) and, with Rerun, galleries."""
    files = [f"results/shapes/{s}.{ext}" for s in SHAPE_SETS for ext in ("parquet", "jsonl")]
    if config["rerun"]:
        files += [f"results/rerun/shapes/{s}.rrd" for s in SHAPE_SETS]
    return files


STUDY_TABLES = ["basic_rate", "row_rate", "formation_rate", "comparison", "failures",
                "shape_sizes", "failure_sizes"]
STUDY_FIGURES = ["fig08_basic_rate", "fig08_failures", "fig08_failure_sizes", "fig09_10_rows",
                 "fig11_formations", "comparison"]
SWEEP_TABLES = ["sweep_rate", "sweep_fixed_h", "sweep_optimum"]
SWEEP_FIGURES = ["sweep_heatmap", "sweep_fixed_h"]
DESIGN_TABLES = {"study": STUDY_TABLES, "sweep": SWEEP_TABLES, "sweep_full": SWEEP_TABLES}
CERTIFIED_TABLES = ["certified_shares", "certified_basic_rate", "certified_row_rate",
                    "certified_formation_rate"]
CERTIFIED_FIGURES = ["fig08_basic_rate", "fig09_10_rows", "fig11_formations"]


def study_targets():
    """Outputs of target `study`: tables, figures and, with Rerun, a summary per set."""
    files = [f"results/study/tables/{t}.csv" for t in STUDY_TABLES]
    files += [f"results/study/figures/{f}.png" for f in STUDY_FIGURES]
    if config["rerun"]:
        files += [f"results/rerun/study/{s}.rrd" for s in SHAPE_SETS]
    return files


def sweep_targets():
    """Outputs of target `sweep`: the sweep's tables and figures."""
    files = [f"results/study/sweep/tables/{t}.csv" for t in SWEEP_TABLES]
    return files + [f"results/study/sweep/figures/{f}.png" for f in SWEEP_FIGURES]


def certified_targets():
    """Outputs of target `certified`: the joined verdicts, their tables and figures."""
    files = ["results/study/certified/verdicts.parquet"]
    files += [f"results/study/certified/tables/{t}.csv" for t in CERTIFIED_TABLES]
    return files + [f"results/study/certified/figures/{f}.png" for f in CERTIFIED_FIGURES]


def certified_design_targets():
    """Outputs of target `certified_design`: the joined design proofs and their rate table."""
    folder = "results/study/certified_design"
    return [f"{folder}/shapes.parquet", f"{folder}/tables/certified_design_rate.csv"]


def sweep_full_targets():
    """Outputs of target `sweep_full`: the full sweep's tables, figures and its claims file."""
    folder = DESIGN_FOLDERS["sweep_full"]
    files = [f"{folder}/tables/{t}.csv" for t in SWEEP_TABLES]
    files += [f"{folder}/figures/{f}.png" for f in SWEEP_FIGURES]
    return files + [f"{folder}/claims.md"]


# --- replay on the Katana -----------------------------------------------------------


def replay_args(driver=None):
    """Options of `cagepipe replay`: the driver (default `replay.driver`), the URDF (when it
    exists) and the replay section as `--options` (ReplayOptions; flags would override)."""
    r = config["replay"]
    urdf = repo_path(r["urdf"]) if r["urdf"] else ""
    return (
        f"--driver {driver or r['driver']} --options {shlex.quote(stage_options('replay'))}"
        + (f" --urdf {shlex.quote(urdf)}" if urdf and os.path.isfile(urdf) else "")
    )


def replay_truth_arg(wildcards, input):
    """`--truth` with the capture (its ground truth is the physics object) for the mujoco driver."""
    return f"--truth {input.capture}" if config["replay"]["driver"] == "mujoco" else ""


def replay_out_dir(wildcards, output):
    """The folder of the replay report."""
    return os.path.dirname(output.report)


def replay_targets():
    """Outputs of target `replay`: per capture (capture_names), a report (and Rerun log) of
    the configured driver and one of the MuJoCo physics replay."""
    files = []
    for stage in ("replay", "replay_physics"):  # kinematic/ROS driver, then MuJoCo physics
        files += [f"results/{stage}/{c}/report.json" for c in capture_names()]
        if config["rerun"]:
            files += [f"results/rerun/{stage}/{c}.rrd" for c in capture_names()]
    return files


# --- SR4000 captures and perception -----------------------------------------------


def capture_folders():
    """Folders whose *.mcap files are perceived: recordings/ and capture.extra_dir."""
    c = config["capture"]
    return [repo_path(d) for d in (c["recordings_dir"], c["extra_dir"]) if d]


def capture_names():
    """{capture name: MCAP path} of every capture in the capture folders."""
    found = {}
    for folder in capture_folders():
        if os.path.isdir(folder):
            for name in sorted(os.listdir(folder)):
                if name.endswith(".mcap"):
                    found.setdefault(name[: -len(".mcap")], os.path.join(folder, name))
    return found


def capture_file(wildcards):
    """The MCAP file of capture {capture}."""
    files = capture_names()
    if wildcards.capture not in files:
        raise WorkflowError(
            f"no capture {wildcards.capture}.mcap in {', '.join(capture_folders())}"
        )
    return files[wildcards.capture]


def perceive_args():
    """Options of `cagepipe perceive`: its inputs (topic, calibration) and the capture section.

    A named topic must be in every capture; without one, the driver's point-cloud topic is read,
    else the cloud is rebuilt from the distance image."""
    c = config["capture"]
    topic = f"--topic {shlex.quote(c['topic'])} " if c["topic"] else ""
    calib = f"--calibration {shlex.quote(repo_path(c['calibration']))} " if c["calibration"] else ""
    return f"{topic}{calib}--options {shlex.quote(stage_options('capture'))}"


def capture_targets():
    """Outputs of target `perceive`: a polygon (and, with Rerun, a log) per capture."""
    names = capture_names()
    files = [f"results/polygons/{n}.json" for n in names]
    if config["rerun"]:
        files += [f"results/rerun/capture/{n}.rrd" for n in names]
    return files


# --- grasp plans by caging --------------------------------------------------------


def plan_targets():
    """Outputs of target `plans`: C-space maps, a plan (and Rerun log) per capture."""
    names = capture_names()
    files = [f"results/cspace/{n}.npz" for n in names]
    files += [f"results/plans/{n}.json" for n in names]
    if config["rerun"]:
        files += [f"results/rerun/plan/{n}.rrd" for n in names]
    return files


# --- robustness under SR4000 noise ------------------------------------------------


ROBUSTNESS_OVERRIDES = {
    "robustness": (),
    "robustness_full": ("robustness_full",),
    "robustness_refined": ("robustness_refined",),
    "robustness_full_refined": ("robustness_full", "robustness_refined"),
}
"""Each robustness experiment and the config sections that override its robustness section."""
ROBUSTNESS_EXPERIMENTS = tuple(ROBUSTNESS_OVERRIDES)


def robustness_section(experiment):
    """The robustness section, with an experiment's overrides applied in order
    (ROBUSTNESS_OVERRIDES)."""
    section = dict(config["robustness"])
    for name in ROBUSTNESS_OVERRIDES[experiment]:
        section.update(config.get(name, {}))
    return section


def robustness_options(wildcards):
    """`--options` of an experiment: its robustness section, the hand and the grid sections."""
    section = robustness_section(wildcards.experiment)
    return json.dumps(
        {"robustness": section, "hand": config["hand"], "grid": config["grid"]}, sort_keys=True
    )


def robustness_items(experiment="robustness"):
    """Object ids of an experiment, from the config alone (`object_ids`)."""
    r = robustness_section(experiment)
    return object_ids(r["demo_objects"], r["random_per_group"], r["mpeg7_shapes"])


def robustness_mpeg7_input(wildcards):
    """The MPEG-7 folder when the experiment takes MPEG-7 shapes (else nothing)."""
    wanted = robustness_section(wildcards.experiment)["mpeg7_shapes"] > 0
    return {"mpeg7": mpeg7_images()} if wanted else {}


def robustness_mpeg7_arg(wildcards, input):
    """`--mpeg7-dir` with the MPEG-7 folder, when the experiment takes MPEG-7 shapes."""
    return f"--mpeg7-dir {input.mpeg7}" if "mpeg7" in input.keys() else ""


def robustness_trial_tables(wildcards):
    """Every object's trial table of an experiment."""
    items = robustness_items(wildcards.experiment)
    return [f"results/{wildcards.experiment}/trials/{i}.parquet" for i in items]


def robustness_out_dir(wildcards, output):
    """The folder of the robustness summary."""
    return os.path.dirname(output.rates)


ROBUSTNESS_OUTPUTS = [
    "rates.csv",
    "per_object.csv",
    "mcnemar.csv",
    "coverage.csv",
    "claims.csv",
    "claims.md",
    "rates.png",
    "coverage.png",
    "calibration.csv",
    "calibration.png",
    "check_levels.csv",
]


def robustness_targets(experiment="robustness"):
    """Outputs of target `robustness` (or `robustness_full`): rates, paired tests, coverage,
    claims rows, plots and, with Rerun, failure logs."""
    files = [f"results/{experiment}/{f}" for f in ROBUSTNESS_OUTPUTS]
    if config["rerun"]:
        files += [f"results/rerun/{experiment}/{i}.rrd" for i in robustness_items(experiment)]
    return files
