# Robustness, one error factor at a time: per object, captures -> conditions (oracle, pose,
# shape, combined) -> plans of every method -> geometric and physics scores on the true object;
# then rates with object-clustered intervals, paired tests, coverage, claims, plots.
# {experiment} is `robustness` (the default, small set), `robustness_full` (the full set),
# `robustness_refined` (the default set perceived with the model-based outline fit) or
# `robustness_full_refined` (the full set perceived with the fit).


wildcard_constraints:
    experiment="|".join(ROBUSTNESS_EXPERIMENTS),


rule robustness_objects:
    input:
        unpack(robustness_mpeg7_input),
    output:
        "results/{experiment}/objects.json",
    log:
        "logs/robustness_objects/{experiment}.log",
    benchmark:
        "results/benchmarks/robustness_objects/{experiment}.tsv"
    params:
        options=robustness_options,
        diameter=config["shapes"]["diameter_mm"],
        mpeg7=robustness_mpeg7_arg,
    conda:
        "../envs/cagepipe.yaml"
    shell:
        "python -m cagepipe robustness objects --options {params.options:q} "
        "--diameter {params.diameter} {params.mpeg7} --out {output} "
        "> {log} 2>&1"


rule robustness_trials:
    input:
        objects="results/{experiment}/objects.json",
    output:
        **outputs_with_rerun(
            "{experiment}", trials="results/{experiment}/trials/{item}.parquet"
        ),
    log:
        "logs/robustness_trials/{experiment}/{item}.log",
    benchmark:
        "results/benchmarks/robustness_trials/{experiment}/{item}.tsv"
    params:
        env=RERUN_ENV,
        options=robustness_options,
        rerun=rerun_arg,
    conda:
        "../envs/cagepipe.yaml"
    shell:
        "{params.env}python -m cagepipe robustness run --objects {input.objects} "
        "--object {wildcards.item} --options {params.options:q} --out {output.trials} "
        "{params.rerun} "
        "> {log} 2>&1"


rule robustness_summary:
    input:
        trials=robustness_trial_tables,
    output:
        rates="results/{experiment}/rates.csv",
        per_object="results/{experiment}/per_object.csv",
        mcnemar="results/{experiment}/mcnemar.csv",
        coverage="results/{experiment}/coverage.csv",
        claims="results/{experiment}/claims.csv",
        claims_md="results/{experiment}/claims.md",
        rates_plot="results/{experiment}/rates.png",
        coverage_plot="results/{experiment}/coverage.png",
        calibration="results/{experiment}/calibration.csv",
        calibration_plot="results/{experiment}/calibration.png",
        check_levels="results/{experiment}/check_levels.csv",
    log:
        "logs/robustness_summary/{experiment}.log",
    benchmark:
        "results/benchmarks/robustness_summary/{experiment}.tsv"
    params:
        folder=robustness_out_dir,
        n_boot=config["robustness"]["n_boot"],
        min_success=lambda wildcards: robustness_section(wildcards.experiment)["min_success"],
    conda:
        "../envs/cagepipe.yaml"
    shell:
        "python -m cagepipe robustness summarise --trials {input.trials} "
        "--out-dir {params.folder} --n-boot {params.n_boot} "
        "--min-success {params.min_success} > {log} 2>&1"


rule robustness:
    input:
        robustness_targets(),


rule robustness_full:
    input:
        robustness_targets("robustness_full"),


rule robustness_refined:
    input:
        robustness_targets("robustness_refined"),


rule robustness_full_refined:
    input:
        robustness_targets("robustness_full_refined"),
