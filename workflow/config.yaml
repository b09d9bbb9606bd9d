# Paper parameters as defaults. Every key is described in workflow/schemas/config.schema.yaml.
grid:
  nx_boxes: 150
  ny_boxes: 150
  ntheta_boxes: 144
  extent_mm: 100.0
  n_b_boxes: 25
  supersample: 3
rerun: true
