# Grasp plans by caging: C-space maps of the hand, then a plan, for every capture.


rule cspace:
    input:
        polygon="results/polygons/{capture}.json",
    output:
        maps="results/cspace/{capture}.npz",
    log:
        "logs/cspace/{capture}.log",
    benchmark:
        "results/benchmarks/cspace/{capture}.tsv"
    params:
        options=stage_options("hand", "plan", "grid"),
    conda:
        "../envs/cagepipe.yaml"
    shell:
        "python -m cagepipe cspace --polygon {input.polygon} --out {output.maps} "
        "--options {params.options:q} > {log} 2>&1"


rule plan:
    input:
        polygon="results/polygons/{capture}.json",
        maps="results/cspace/{capture}.npz",
    output:
        **outputs_with_rerun("plan", plan="results/plans/{capture}.json"),
    log:
        "logs/plan/{capture}.log",
    benchmark:
        "results/benchmarks/plan/{capture}.tsv"
    params:
        env=RERUN_ENV,
        options=stage_options("hand", "plan", "grid", "certify"),
        rerun=rerun_arg,
    conda:
        "../envs/cagepipe.yaml"
    shell:
        "{params.env}python -m cagepipe plan --polygon {input.polygon} --cspace {input.maps} "
        "--out {output.plan} --item {wildcards.capture} --options {params.options:q} {params.rerun} "
        "> {log} 2>&1"


rule plans:
    input:
        plan_targets(),
