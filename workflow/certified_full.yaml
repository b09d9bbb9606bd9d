# The design-level certification at full size: every shape of every set (4100) for the basic
# design and the one-actuator rows, in jobs of 100 shapes. Needs the full sweep's shards.
#   snakemake --cores 2 certified_design --configfile workflow/certified_full.yaml
study:
  certified_design:
    shapes_per_set: 1100
    shapes_per_chunk: 100
