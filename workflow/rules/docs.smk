# Result pages: docs/results/*.md written from results/ by `cagepipe report pages`, each
# stamped with the commit and the date. Target `docs` runs the default target first; a long
# run's page (sweep_full, certified, certified_design, robustness_full) is rewritten when its
# results exist, and kept as it is when they do not.

DOCS_LONG_RUN_RESULTS = [
    "results/study/sweep_full/claims.csv",
    "results/study/certified/tables/certified_shares.csv",
    "results/study/certified_design/tables/certified_design_rate.csv",
    "results/robustness_full/rates.csv",
]


rule docs:
    input:
        default=all_targets(),
        long_runs=[path for path in DOCS_LONG_RUN_RESULTS if os.path.exists(path)],
    output:
        study="docs/results/study.md",
        robustness="docs/results/robustness.md",
        timings="docs/results/timings.md",
    log:
        "logs/docs/docs.log",
    params:
        pages=lambda wildcards, output: os.path.dirname(output.study),
    conda:
        "../envs/cagepipe.yaml"
    shell:
        "python -m cagepipe report pages --results results --out-dir {params.pages} "
        "> {log} 2>&1"
