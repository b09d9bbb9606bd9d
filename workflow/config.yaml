# Paper parameters as defaults. Every key is described in workflow/schemas/config.schema.yaml.
grid:
  nx_boxes: 150
  ny_boxes: 150
  ntheta_boxes: 144
  extent_mm: 100.0
  n_b_boxes: 25
  supersample: 3
rerun: true
shapes:
  diameter_mm: 80.0
  random_shapes: 1000
  random_seeds: {a: 1, b: 2, c: 3}
  mpeg7_dir: ../shared/data/mpeg7
  mpeg7_shapes: 1100
  mpeg7_all: false
  mpeg7_seed: 0
  mpeg7_tolerance_mm: 0.5
  mpeg7_url: http://www.dabi.temple.edu/~shape/MPEG7/MPEG7dataset.zip
  mpeg7_sha256: null
study:
  finger_radius_mm: 0.0
  widths_mm: [16, 32, 48, 64, 80]
  heights_mm: [10, 20, 30, 40]
  square_sides_mm: [16, 32, 48, 64, 80]
  shapes_per_shard: 125
  failure_examples: 4
  certify_per_set: 500
  certify_seed: 0
  certify_per_chunk: 50
  certify_retry_rounds: 0
  certified_design:
    shapes_per_set: 100
    seed: 0
    shapes_per_chunk: 25
    rows_h_mm: [10, 20, 30, 40]
    retry_rounds: 64
    method: slabs
    delta_mm: 0.05
  sweep:
    min_mm: 10
    max_mm: 80
    step_mm: 5
    shapes_per_set: 25
    seed: 0
    shapes_per_shard: 25
    full_shapes_per_shard: 100
replay:
  driver: sim
  tool_length_mm: 90.0
  grasp_height_mm: 5.0
  approach_height_mm: 40.0
  lift_height_mm: 40.0
  place: {x_mm: 250.0, y_mm: 0.0, theta_rad: 0.0}
  goal: {x_mm: 200.0, y_mm: -200.0, theta_rad: 0.0}
  velocity_scale: 0.5
  acceleration_rad_s2: 1.5
  control_rate_hz: 100.0
  urdf: ../shared/data/katana/katana_450_6m90a.urdf
  physics:  # the mujoco driver; reasons and sources in workflow/schemas/config.schema.yaml
    timestep_s: 0.002
    cone: elliptic
    impratio: 10.0
    solref_time_s: 0.004
    solref_damping: 1.0
    condim: 4
    friction: 0.5
    torsional_friction_m: 0.001
    noslip_iterations: 10
    object_height_mm: 30.0
    density_kg_m3: 700.0
    force_limit_n: 20.0
    finger_length_mm: 40.0
    overtravel_mm: 10.0
    hold_s: 1.0
    sample_hz: 100.0
    lift_tolerance_mm: 5.0
    slip_tolerance_mm: 1.0
hand:
  fixed_distance_mm: 30.0
  width_min_mm: 10.0
  width_max_mm: 80.0
  finger_radius_mm: 5.0
plan:
  square: false
  width_step_mm: 2.0
  certified: false
  certify: true
  min_success: 0.9
  chance_samples: 32
  chance_confirm: 384
  chance_control_mm: 0.0  # the arm's control error the chance plan's samples carry
  chance_control_deg: 0.0
  chance_physics_candidates: 4  # MuJoCo check of the best-ranked candidates (0: off)
  chance_physics_samples: 8
  chance_physics_alpha: 0.05  # refuse when the check's holds reject success >= min_success
certify:
  delta_mm: null  # no tolerance; 0.05 (mm) makes plans δ-robust, at minutes on some captures
capture:
  recordings_dir: recordings
  extra_dir: null
  topic: null  # the driver's /swissranger/pointcloud2_raw, else the distance image
  calibration: null
  simplify_tolerance_mm: 1.5
  max_diameter_mm: 100.0
  plate_z_mm: 0.0
  refine_outline: false
robustness:
  demo_objects: [box, octagon, triangle, concave_l, concave_u]
  random_per_group: 2
  random_seed: 8
  mpeg7_shapes: 4
  mpeg7_seed: 8
  captures: 1
  noise_levels: [0.0, 1.0, 2.0]
  pose_errors_mm: [0.0, 2.0, 4.0, 7.0]
  combined_level: 1.0
  physics: true
  n_boot: 2000
  min_success: 0.9
  chance_samples: 32
  chance_confirm: 384
  chance_physics_candidates: 4
  chance_physics_samples: 8
  chance_physics_alpha: 0.05
  control_error_mm: 2.0
  control_error_deg: 2.0
  pose_jitter_mm: 10.0
  frames: 20
  refine_outline: false  # the model-based outline fit (models the captures' simulator)
  width_step_mm: 2.0
  friction: 0.4
  approach_margin_mm: 5.0
  antipodal_theta_step_deg: 5.0
  antipodal_offset_step_mm: 2.0
  grid_boxes_xy: 196
  grid_extent_mm: 130.0
  seed: 0
  max_failure_logs: 60
robustness_full:  # the target conditions on 155 objects; the noise sweep is the default set's
  random_per_group: 30
  mpeg7_shapes: 60
  captures: 1
  noise_levels: [1.0]
robustness_refined:  # the default set, perceived with the outline fit (models the captures' simulator)
  refine_outline: true
# robustness_full_refined: the full set (robustness_full) perceived with the fit (robustness_refined)
