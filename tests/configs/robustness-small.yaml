# A tiny robustness experiment for the tests: two demo objects and one MPEG-7 shape, one capture
# per noise level (0x, 1x) of 5 frames, a coarse C-space, coarse width and antipodal steps and few
# chance samples, and a MuJoCo check of one candidate on two samples.
#   snakemake --configfile tests/configs/robustness-small.yaml --cores 2 robustness
grid:
  ntheta_boxes: 72
robustness:
  demo_objects: [box, triangle]
  random_per_group: 0
  mpeg7_shapes: 1
  captures: 1
  noise_levels: [0.0, 1.0]
  width_step_mm: 5.0
  antipodal_theta_step_deg: 10.0
  antipodal_offset_step_mm: 3.0
  grid_boxes_xy: 98
  max_failure_logs: 5
  frames: 5
  chance_samples: 8
  chance_confirm: 24
  chance_physics_candidates: 1
  chance_physics_samples: 2
