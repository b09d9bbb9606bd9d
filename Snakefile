# cagepipe: table of contents. Rules live in workflow/rules/, helpers in common.smk.
from snakemake.utils import min_version, validate

min_version("9.0")


configfile: "workflow/config.yaml"


validate(config, "workflow/schemas/config.schema.yaml")


include: "workflow/rules/common.smk"
include: "workflow/rules/shapes.smk"
include: "workflow/rules/capture.smk"
include: "workflow/rules/plan.smk"
include: "workflow/rules/study.smk"
include: "workflow/rules/replay.smk"
include: "workflow/rules/robustness.smk"
include: "workflow/rules/docs.smk"


rule all:
    input:
        all_targets(),
    default_target: True
