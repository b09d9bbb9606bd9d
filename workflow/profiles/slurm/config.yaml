# Snakemake workflow profile for a SLURM cluster (snakemake-executor-plugin-slurm; README
# "Running on a SLURM cluster"). From the repository root:
#   snakemake --executor slurm --workflow-profile workflow/profiles/slurm [target]
# Resources live here, never in workflow/config.yaml. Units: runtime in minutes, mem_mb in MB.
# Figures measured on the full-size grid (150 x 150 x 144): one study shard of 6 shapes x 20
# formations peaks at 0.26 GB and runs in about 6 s, so the limits below are generous.
executor: slurm
jobs: 100
latency-wait: 60
printshellcmds: true
default-resources:
  runtime: 15
  mem_mb: 1000
  cpus_per_task: 1
  # Your site's values (`sacctmgr show associations user=$USER format=account`,
  # `sinfo --summarize`). Leave them unset when the cluster has a default partition and no
  # accounts, like the one-node cluster of scripts/slurm-local.sh. Edit them here: a
  # --default-resources on the command line replaces this whole list.
  # slurm_account: my_account
  # slurm_partition: my_partition
set-resources:
  shapes_mpeg7:
    runtime: 30
  study_shard:
    runtime: 60
    mem_mb: 2000
  sweep_shard:
    runtime: 60
    mem_mb: 2000
  sweep_full_shard: # 100 shapes x 225 formations: 70-110 s and 0.4 GB on the shared 2-core box
    runtime: 30
    mem_mb: 2000
  study_certified_chunk: # 50 verdicts: about a second each, the worst tens of seconds (shared box)
    runtime: 30
    mem_mb: 2000
  study_certified_design_chunk: # 25 shapes x their caged formations until a proven cage (shared box)
    runtime: 60
    mem_mb: 2000
  study_rerun: # not measured (the small config runs without Rerun); generous
    runtime: 30
    mem_mb: 4000
