# Snakemake workflow profile for running on this machine (the local executor). Use from the
# repository root: snakemake --workflow-profile workflow/profiles/default [target]
# (Snakemake only finds a default profile by itself at profiles/default next to the Snakefile,
# so name this one explicitly; scripts/run.sh passes --cores instead.)
cores: all
printshellcmds: true
rerun-incomplete: true
