# Result pages: docs/results/*.md written from results/ by `cagepipe report pages`, each
# stamped with the commit and the date. Target `docs` runs the default target first. A long
# run's page (sweep_full, certified, certified_design, robustness_full, robustness_refined,
# robustness_full_refined) is rewritten when that run's results exist and kept as it is when
# they do not. Those results are not inputs, so `snakemake docs` never starts a long run; their
# modification times are a param, so the pages are rewritten after a long run changes them (run
# the long target, then `docs`).

DOCS_LONG_RUN_RESULTS = [
    "results/study/sweep_full/claims.csv",
    "results/study/certified/tables/certified_shares.csv",
    "results/study/certified_design/tables/certified_design_rate.csv",
    "results/robustness_full/rates.csv",
    "results/robustness_refined/rates.csv",
    "results/robustness_full_refined/rates.csv",
]


rule docs:
    input:
        all_targets(),
    output:
        study="docs/results/study.md",
        robustness="docs/results/robustness.md",
        timings="docs/results/timings.md",
    log:
        "logs/docs/docs.log",
    params:
        pages=lambda wildcards, output: os.path.dirname(output.study),
        long_runs=lambda wildcards: [
            f"{path}@{os.path.getmtime(path):.0f}"
            for path in DOCS_LONG_RUN_RESULTS
            if os.path.exists(path)
        ],
    conda:
        "../envs/cagepipe.yaml"
    shell:
        "python -m cagepipe report pages --results results --out-dir {params.pages} "
        "> {log} 2>&1"
