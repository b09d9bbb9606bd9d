# The formation study: shards (set x chunk of shapes x every formation), tables,
# figures, claims, Rerun summaries; the fine sweep of w and h.


# The study and the sweep differ only in their design (formations, shapes sampled, tables):
# one set of rules, named {design}_formations, {design}_shard and {design}_tables.
for design, folder in DESIGN_FOLDERS.items():

    rule:
        name:
            f"{design}_formations"
        output:
            f"{folder}/formations.json",
        log:
            f"logs/{design}_formations/{design}.log",
        benchmark:
            f"results/benchmarks/{design}_formations/{design}.tsv"
        params:
            args=formation_args(design),
        conda:
            "../envs/cagepipe.yaml"
        shell:
            "python -m cagepipe study formations {params.args} --out {output} > {log} 2>&1"

    rule:
        name:
            f"{design}_shard"
        input:
            shapes="results/shapes/{shape_set}.parquet",
            formations=f"{folder}/formations.json",
        output:
            f"{folder}/{{shape_set}}/{{shard}}.parquet",
        log:
            f"logs/{design}_shard/{{shape_set}}/{{shard}}.log",
        benchmark:
            f"results/benchmarks/{design}_shard/{{shape_set}}/{{shard}}.tsv"
        params:
            args=shard_args(design),
        conda:
            "../envs/cagepipe.yaml"
        shell:
            "python -m cagepipe study run --shapes {input.shapes} --formations {input.formations} "
            "--shard {wildcards.shard} {params.args} --out {output} > {log} 2>&1"

    rule:
        name:
            f"{design}_tables"
        input:
            shards=design_shards(design),
            formations=f"{folder}/formations.json",
            shapes=table_shapes(design),
        output:
            csv=expand(f"{folder}/tables/{{table}}.csv", table=DESIGN_TABLES[design]),
            parquet=expand(f"{folder}/tables/{{table}}.parquet", table=DESIGN_TABLES[design]),
        log:
            f"logs/{design}_tables/{design}.log",
        benchmark:
            f"results/benchmarks/{design}_tables/{design}.tsv"
        params:
            folder=lambda wildcards, output: os.path.dirname(output.csv[0]),
            sweep="--sweep" if design in ("sweep", "sweep_full") else "",
            shapes=table_shapes_arg,
        conda:
            "../envs/cagepipe.yaml"
        shell:
            "python -m cagepipe study tables {params.sweep} --shards {input.shards} "
            "--formations {input.formations} {params.shapes} --out-dir {params.folder} "
            "> {log} 2>&1"


rule study_figures:
    input:
        tables=rules.study_tables.output.parquet,
        formations="results/study/formations.json",
        shapes=expand("results/shapes/{shape_set}.parquet", shape_set=SHAPE_SETS),
    output:
        report(
            "results/study/figures/fig08_basic_rate.png",
            caption="../report/fig08_basic_rate.rst",
            category="Formation study",
        ),
        report(
            "results/study/figures/fig08_failures.png",
            caption="../report/fig08_failures.rst",
            category="Formation study",
        ),
        report(
            "results/study/figures/fig08_failure_sizes.png",
            caption="../report/fig08_failure_sizes.rst",
            category="Formation study",
        ),
        report(
            "results/study/figures/fig09_10_rows.png",
            caption="../report/fig09_10_rows.rst",
            category="Formation study",
        ),
        report(
            "results/study/figures/fig11_formations.png",
            caption="../report/fig11_formations.rst",
            category="Formation study",
        ),
        report(
            "results/study/figures/comparison.png",
            caption="../report/comparison.rst",
            category="Formation study",
        ),
    log:
        "logs/study_figures/study.log",
    benchmark:
        "results/benchmarks/study_figures/study.tsv"
    params:
        tables=lambda wildcards, input: os.path.dirname(input.tables[0]),
        folder=lambda wildcards, output: os.path.dirname(output[0]),
        examples=config["study"]["failure_examples"],
    conda:
        "../envs/cagepipe.yaml"
    shell:
        "python -m cagepipe study figures --tables {params.tables} "
        "--formations {input.formations} --shapes {input.shapes} "
        "--examples {params.examples} --out-dir {params.folder} > {log} 2>&1"


# The figures and the claims of the two sweeps: the sample's (in rule all) and the full one's.
for design, claims_path in (
    ("sweep", "results/study/claims.md"),
    ("sweep_full", "results/study/sweep_full/claims.md"),
):
    folder = DESIGN_FOLDERS[design]

    rule:
        name:
            f"{design}_figures"
        input:
            tables=getattr(rules, f"{design}_tables").output.parquet,
            formations=f"{folder}/formations.json",
        output:
            report(
                f"{folder}/figures/sweep_heatmap.png",
                caption="../report/sweep_heatmap.rst",
                category="Fine sweep" if design == "sweep" else "Full sweep",
            ),
            report(
                f"{folder}/figures/sweep_fixed_h.png",
                caption="../report/sweep_fixed_h.rst",
                category="Fine sweep" if design == "sweep" else "Full sweep",
            ),
        log:
            f"logs/{design}_figures/{design}.log",
        benchmark:
            f"results/benchmarks/{design}_figures/{design}.tsv"
        params:
            tables=lambda wildcards, input: os.path.dirname(input.tables[0]),
            folder=lambda wildcards, output: os.path.dirname(output[0]),
        conda:
            "../envs/cagepipe.yaml"
        shell:
            "python -m cagepipe study figures --sweep --tables {params.tables} "
            "--formations {input.formations} --out-dir {params.folder} > {log} 2>&1"

    rule:
        name:
            "study_claims" if design == "sweep" else f"{design}_claims"
        input:
            unpack(claims_inputs(design)),
            study=rules.study_tables.output.parquet,
            sweep=getattr(rules, f"{design}_tables").output.parquet,
            formations="results/study/formations.json",
        output:
            md=report(
                claims_path,
                caption="../report/claims.rst",
                category="Claims",
            ),
            csv=claims_path.replace(".md", ".csv"),
        log:
            f"logs/{design}_claims/claims.log",
        benchmark:
            f"results/benchmarks/{design}_claims/claims.tsv"
        params:
            study=lambda wildcards, input: os.path.dirname(input.study[0]),
            sweep=lambda wildcards, input: os.path.dirname(input.sweep[0]),
            certified=certified_tables_arg,
        conda:
            "../envs/cagepipe.yaml"
        shell:
            "python -m cagepipe study claims --study-tables {params.study} "
            "--sweep-tables {params.sweep} --formations {input.formations} {params.certified} "
            "--out {output.md} > {log} 2>&1"


# Not in rule all: the certified sample, a job per set and chunk of its seeded stratified sample
# (study.certify_per_chunk verdicts; about a second of CPU a verdict, tens of seconds at worst).
rule study_certified_chunk:
    input:
        shards=study_set_shards,
        shapes="results/shapes/{shape_set}.parquet",
        formations="results/study/formations.json",
    output:
        "results/study/certified/{shape_set}/{chunk}.parquet",
    log:
        "logs/study_certified_chunk/{shape_set}/{chunk}.log",
    benchmark:
        "results/benchmarks/study_certified_chunk/{shape_set}/{chunk}.tsv"
    params:
        options=shlex.quote(stage_options("study", "grid")),
    conda:
        "../envs/cagepipe.yaml"
    shell:
        "python -m cagepipe study certify --shards {input.shards} --shapes {input.shapes} "
        "--formations {input.formations} --options {params.options} "
        "--chunk {wildcards.chunk} --out {output} > {log} 2>&1"


rule study_certified_tables:
    input:
        chunks=certified_chunks(),
        study=rules.study_tables.output.parquet,
    output:
        verdicts="results/study/certified/verdicts.parquet",
        csv=expand("results/study/certified/tables/{table}.csv", table=CERTIFIED_TABLES),
        parquet=expand("results/study/certified/tables/{table}.parquet", table=CERTIFIED_TABLES),
    log:
        "logs/study_certified_tables/study.log",
    benchmark:
        "results/benchmarks/study_certified_tables/study.tsv"
    params:
        study=lambda wildcards, input: os.path.dirname(input.study[0]),
        folder=lambda wildcards, output: os.path.dirname(output.csv[0]),
    conda:
        "../envs/cagepipe.yaml"
    shell:
        "python -m cagepipe study certified-tables --verdicts {input.chunks} "
        "--study-tables {params.study} --out {output.verdicts} --tables-dir {params.folder} "
        "> {log} 2>&1"


rule study_certified_figures:
    input:
        tables=rules.study_certified_tables.output.parquet,
        formations="results/study/formations.json",
    output:
        report(
            "results/study/certified/figures/fig08_basic_rate.png",
            caption="../report/certified_figures.rst",
            category="Certified sample",
        ),
        report(
            "results/study/certified/figures/fig09_10_rows.png",
            caption="../report/certified_figures.rst",
            category="Certified sample",
        ),
        report(
            "results/study/certified/figures/fig11_formations.png",
            caption="../report/certified_figures.rst",
            category="Certified sample",
        ),
    log:
        "logs/study_certified_figures/study.log",
    benchmark:
        "results/benchmarks/study_certified_figures/study.tsv"
    params:
        tables=lambda wildcards, input: os.path.dirname(input.tables[0]),
        folder=lambda wildcards, output: os.path.dirname(output[0]),
    conda:
        "../envs/cagepipe.yaml"
    shell:
        "python -m cagepipe study figures --certified --tables {params.tables} "
        "--formations {input.formations} --out-dir {params.folder} > {log} 2>&1"


# Not in rule all: design-level certification, a job per set, design (the basic design or a
# one-actuator row h) and chunk of study.certified_design.shapes_per_chunk sampled shapes.
rule study_certified_design_chunk:
    input:
        unpack(certified_design_input),
        shapes="results/shapes/{shape_set}.parquet",
    output:
        "results/study/certified_design/{shape_set}/{design}/{chunk}.parquet",
    log:
        "logs/study_certified_design_chunk/{shape_set}/{design}/{chunk}.log",
    benchmark:
        "results/benchmarks/study_certified_design_chunk/{shape_set}/{design}/{chunk}.tsv"
    params:
        options=shlex.quote(stage_options("study", "grid")),
    conda:
        "../envs/cagepipe.yaml"
    shell:
        "python -m cagepipe study certify-design --shards {input.shards} "
        "--shapes {input.shapes} --formations {input.formations} --design {wildcards.design} "
        "--options {params.options} --chunk {wildcards.chunk} --out {output} > {log} 2>&1"


rule study_certified_design_tables:
    input:
        chunks=certified_design_chunks(),
    output:
        shapes="results/study/certified_design/shapes.parquet",
        csv="results/study/certified_design/tables/certified_design_rate.csv",
        parquet="results/study/certified_design/tables/certified_design_rate.parquet",
    log:
        "logs/study_certified_design_tables/study.log",
    benchmark:
        "results/benchmarks/study_certified_design_tables/study.tsv"
    params:
        folder=lambda wildcards, output: os.path.dirname(output.csv),
    conda:
        "../envs/cagepipe.yaml"
    shell:
        "python -m cagepipe study certified-design-tables --proofs {input.chunks} "
        "--out {output.shapes} --tables-dir {params.folder} > {log} 2>&1"


rule study_rerun:
    input:
        shards=study_set_shards,
        shapes="results/shapes/{shape_set}.parquet",
        formations="results/study/formations.json",
    output:
        summary="results/rerun/study/{shape_set}.rrd",
        failures=directory("results/rerun/study/{shape_set}-failures"),
    log:
        "logs/study_rerun/{shape_set}.log",
    benchmark:
        "results/benchmarks/study_rerun/{shape_set}.tsv"
    params:
        env=RERUN_ENV,
        examples=config["study"]["failure_examples"],
    conda:
        "../envs/cagepipe.yaml"
    shell:
        "{params.env}python -m cagepipe study rerun --shards {input.shards} "
        "--shapes {input.shapes} --formations {input.formations} "
        "--examples {params.examples} --out {output.summary} "
        "--failures-dir {output.failures} > {log} 2>&1"


rule study:
    input:
        study_targets(),


rule sweep:
    input:
        sweep_targets(),


rule claims:
    input:
        "results/study/claims.md",


rule certified:
    input:
        certified_targets(),


rule certified_design:
    input:
        certified_design_targets(),


# Not in rule all: 922,500 tests (225 formations x 4100 shapes).
rule sweep_full:
    input:
        sweep_full_targets(),
