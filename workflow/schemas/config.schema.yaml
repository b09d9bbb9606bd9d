$schema: "https://json-schema.org/draft/2020-12/schema"
description: cagepipe workflow configuration (lengths in mm, angles in rad)
type: object
properties:
  grid:
    description: the C-space grid of the caging test (paper, section III-B)
    type: object
    default: {}
    properties:
      nx_boxes:
        description: boxes along x
        type: integer
        minimum: 4
        default: 150
      ny_boxes:
        description: boxes along y (equal to nx_boxes)
        type: integer
        minimum: 4
        default: 150
      ntheta_boxes:
        description: boxes along θ over [0, 2π)
        type: integer
        minimum: 4
        default: 144
      extent_mm:
        description: half-width L of the x and y range [-L, L]
        type: number
        exclusiveMinimum: 0
        default: 100.0
      n_b_boxes:
        description: caged when the largest enclosed free region has more than this many boxes
        type: integer
        minimum: 0
        default: 25
      supersample:
        description: meta-object lattice refinement (odd); finger offsets rounded to c/supersample
        type: integer
        minimum: 1
        default: 3
  rerun:
    description: write Rerun .rrd logs under results/rerun/
    type: boolean
    default: true
  shapes:
    description: the study's shape sets; all shapes fit a circle of diameter_mm
    type: object
    default: {}
    properties:
      diameter_mm:
        description: diameter D of the background circle every shape is fitted to
        type: number
        exclusiveMinimum: 0
        default: 80.0
      random_shapes:
        description: shapes per random generator group (a, b, c; paper 1000)
        type: integer
        minimum: 1
        default: 1000
      random_seeds:
        description: seed of each random group; the same seed gives a byte-identical set
        type: object
        default: {a: 1, b: 2, c: 3}
        properties:
          a: {type: integer, default: 1, description: seed of group a (16 rays)}
          b: {type: integer, default: 2, description: seed of group b (8 rays)}
          c: {type: integer, default: 3, description: seed of group c (4 rays)}
      mpeg7_dir:
        description: >-
          folder of the 1400 MPEG-7 CE-Shape-1 GIFs (relative paths from the Snakefile's
          folder); when it does not exist, rule mpeg7_download fetches mpeg7_url instead
        type: string
        default: ../shared/data/mpeg7
      mpeg7_shapes:
        description: size of the seeded, class-stratified MPEG-7 sample (paper 1100)
        type: integer
        minimum: 1
        default: 1100
      mpeg7_all:
        description: take all imported MPEG-7 shapes instead of the sample
        type: boolean
        default: false
      mpeg7_seed:
        description: seed of the MPEG-7 sample
        type: integer
        default: 0
      mpeg7_tolerance_mm:
        description: Douglas-Peucker tolerance after scaling (halved while the area changes > 1 %)
        type: number
        exclusiveMinimum: 0
        default: 0.5
      mpeg7_url:
        description: official CE-Shape-1 zip, fetched only when mpeg7_dir does not exist (null - never)
        type: [string, "null"]
        default: http://www.dabi.temple.edu/~shape/MPEG7/MPEG7dataset.zip
      mpeg7_sha256:
        description: expected SHA-256 of the downloaded archive (null - not checked; the 70 x 20 GIFs always are)
        type: [string, "null"]
        default: null
  study:
    description: the formation study, its formations, sharding and fine sweep
    type: object
    default: {}
    properties:
      finger_radius_mm:
        description: finger radius r_f of every study formation (0 - point fingers, as the paper's study)
        type: number
        minimum: 0
        default: 0.0
      widths_mm:
        description: columns w (x) of the basic design grid (Fig. 7)
        type: array
        items: {type: number, exclusiveMinimum: 0}
        minItems: 1
        default: [16, 32, 48, 64, 80]
      heights_mm:
        description: rows h (y, the fixed actuator) of the basic design grid, D/8 steps
        type: array
        items: {type: number, exclusiveMinimum: 0}
        minItems: 1
        default: [10, 20, 30, 40]
      square_sides_mm:
        description: sides w = h of the Fig. 1(d) square formations
        type: array
        items: {type: number, exclusiveMinimum: 0}
        default: [16, 32, 48, 64, 80]
      shapes_per_shard:
        description: shapes per study job (each job tests them with every formation)
        type: integer
        minimum: 1
        default: 125
      failure_examples:
        description: shapes caged by no basic formation drawn (figure, Rerun) per set
        type: integer
        minimum: 0
        default: 4
      certify_per_set:
        description: caged verdicts per set certified (target certified), stratified by row h
        type: integer
        minimum: 1
        default: 500
      certify_seed: {type: integer, default: 0, description: seed of the certified sample}
      certify_per_chunk:
        description: verdicts of a set's certified sample per job (study_certified_chunk)
        type: integer
        minimum: 1
        default: 50
      certify_retry_rounds:
        description: >
          leak refinements of a second pass over the certified sample's undecided verdicts
          (0, or not above the certifier's default of 16: no second pass; 64 decided 9 of 47
          undecided verdicts of a 100-verdict pilot and more than doubled its time)
        type: integer
        minimum: 0
        default: 0
      certified_design:
        description: >
          design-level certification (target certified_design): per sampled shape, whether the
          basic design and each one-actuator row cage it with a proven cage
        type: object
        default: {}
        properties:
          shapes_per_set:
            description: seeded sample of shapes per set (caged or not) whose designs are certified
            type: integer
            minimum: 1
            default: 100
          seed: {type: integer, default: 0, description: seed of the shape sample}
          shapes_per_chunk:
            description: shapes of a set's sample per job (a job per set, design and chunk)
            type: integer
            minimum: 1
            default: 25
          rows_h_mm:
            description: >
              one-actuator rows (h fixed, every width of the full sweep) certified beside the
              basic design; they read the full sweep's shards (empty: the basic design only)
            type: array
            items: {type: number, exclusiveMinimum: 0}
            default: [10, 20, 30, 40]
          retry_rounds:
            description: >
              leak refinements of a second pass over a shape's undecided formations when none
              is a proven cage (0, or not above the certifier's default of 16: none)
            type: integer
            minimum: 0
            default: 64
          method:
            description: >
              the certifier: slabs (δ-complete on exact θ-slabs: cage for fingers thinner by
              delta_mm, exact escape, or marginal; never undecided) or boxes (the refined grids)
            enum: [slabs, boxes]
            default: slabs
          delta_mm:
            description: the tolerance δ in mm (a cage holds for fingers thinner by δ)
            type: number
            minimum: 0.01
            default: 0.05
      sweep:
        description: the fine sweep of w and h (target sweep)
        type: object
        default: {}
        properties:
          min_mm: {type: number, exclusiveMinimum: 0, default: 10, description: smallest w and h}
          max_mm: {type: number, exclusiveMinimum: 0, default: 80, description: largest w and h}
          step_mm: {type: number, exclusiveMinimum: 0, default: 5, description: step of w and h}
          shapes_per_set:
            description: seeded sample of shapes per set tested in the sweep (225 formations each)
            type: integer
            minimum: 1
            default: 25
          seed: {type: integer, default: 0, description: seed of the sweep's shape sample}
          shapes_per_shard:
            description: shapes per sweep job
            type: integer
            minimum: 1
            default: 25
          full_shapes_per_shard:
            description: shapes per job of the full sweep (target sweep_full, every shape)
            type: integer
            minimum: 1
            default: 100
  hand:
    description: >
      the one-actuator hand of section V (h fixed along y, w actuated along x), read by plan
      and robustness (the square hand and the antipodal jaws share its range and fingers);
      replay reads the hand a plan carries
    type: object
    default: {}
    additionalProperties: false
    properties:
      fixed_distance_mm:
        description: fixed inter-finger distance h along y (3/8 of the 80 mm circle)
        type: number
        exclusiveMinimum: 0
        default: 30.0
      width_min_mm:
        description: actuated inter-finger distance w along x, fully closed
        type: number
        exclusiveMinimum: 0
        default: 10.0
      width_max_mm:
        description: actuated inter-finger distance w along x, fully open
        type: number
        exclusiveMinimum: 0
        default: 80.0
      finger_radius_mm:
        description: pole finger radius r_f (an assumption; the paper does not give it)
        type: number
        minimum: 0
        default: 5.0
  plan:
    description: grasp plans by caging with the hand of section hand (target plans)
    type: object
    default: {}
    properties:
      square:
        description: plan with the Fig. 1(d) square version of the hand (w = h, one actuator)
        type: boolean
        default: false
      width_step_mm:
        description: step of the open widths planned over and closed through in the squeeze
        type: number
        exclusiveMinimum: 0
        default: 2.0
      certified:
        description: plan on the certified C-obstacle rule (sound cages, far fewer of them)
        type: boolean
        default: false
      certify:
        description: >
          plan only proven cages (each candidate region certified on refined local grids:
          proof cage / escape / marginal, section certify) at the largest certified margin
        type: boolean
        default: true
      min_success:
        description: >-
          `plan --chance` accepts a plan when the lower end of the 95 % Wilson interval of its
          estimated success is at least this
        type: number
        minimum: 0
        maximum: 1
        default: 0.9
      chance_samples:
        description: "`plan --chance` ranks its candidates on this many outline samples (K)"
        type: integer
        minimum: 1
        maximum: 10000
        default: 32
      chance_confirm:
        description: fresh outline samples the estimate of the chosen `plan --chance` rests on
        type: integer
        minimum: 1
        maximum: 10000
        default: 384
      chance_control_mm:
        description: >-
          bound (mm) of the arm's uniform control error in x and y that `plan --chance`'s
          samples carry (0: the hand goes exactly where it is sent)
        type: number
        minimum: 0
        default: 0.0
      chance_control_deg:
        description: bound (degrees) of the arm's uniform control error in θ of those samples
        type: number
        minimum: 0
        default: 0.0
      chance_physics_candidates:
        description: >-
          `plan --chance` simulates this many of its best-ranked candidates in MuJoCo and
          takes the first that holds on all its checked samples (0: no check)
        type: integer
        minimum: 0
        maximum: 100
        default: 4
      chance_physics_samples:
        description: ranking samples each checked candidate is simulated on
        type: integer
        minimum: 1
        maximum: 100
        default: 8
      chance_physics_alpha:
        description: >-
          level of the check's one-sided binomial test: a choice whose MuJoCo holds reject
          success >= min_success at this level is refused (1: refused at any slip)
        type: number
        exclusiveMinimum: 0
        maximum: 1
        default: 0.05
  certify:
    description: certification where a verdict drives a robot (plans, cage --certify)
    type: object
    default: {}
    properties:
      delta_mm:
        description: >
          tolerance δ (mm, about a finger's manufacturing tolerance): a proven cage holds with
          every finger thinner by δ, an escape is an exact path, and what is neither is
          marginal (an escape proven for fingers thinner by at most 2δ); the finest grid
          follows from δ, so no answer is left undecided by the grids; null: no tolerance
          (cage, escape or undecided at the default floor), the default while δ = 0.05 mm
          costs minutes on some recordings
        type: [number, "null"]
        minimum: 0.01
        default: null
  capture:
    description: SR4000 captures and perception (target perceive)
    type: object
    default: {}
    properties:
      recordings_dir:
        description: folder of the committed (simulated) captures, every *.mcap is perceived
        type: string
        default: recordings
      extra_dir:
        description: a further folder of captures (e.g. your own recordings), or null
        type: [string, "null"]
        default: null
      topic:
        description: point-cloud topic (sensor_msgs PointCloud2 or foxglove.PointCloud) that every capture must hold, or null for the driver's /swissranger/pointcloud2_raw, falling back to the distance image when a capture lacks it
        type: [string, "null"]
        default: null
      calibration:
        description: camera extrinsics YAML used instead of /tf_static (parent_frame, child_frame, translation_m, rotation_xyzw), or null
        type: [string, "null"]
        default: null
      simplify_tolerance_mm:
        description: approxPolyDP tolerance of the perceived polygon
        type: number
        exclusiveMinimum: 0
        default: 1.5
      max_diameter_mm:
        description: a target wider than this (smallest enclosing circle) is "no target"
        type: number
        exclusiveMinimum: 0
        default: 100.0
      plate_z_mm:
        description: plate height in the arm base frame; the range calibration moves the fitted plate there
        type: number
        default: 0.0
      refine_outline:
        description: refine the outline with the SR4000's forward model (sub-pixel vertices, per-vertex covariance); off by default, as the refined outlines move plans of the committed recordings and cost 1.5-3 s a capture
        type: boolean
        default: false
  replay:
    description: replay of the capture plans on the Katana 450 6M90A (target replay)
    type: object
    default: {}
    properties:
      driver:
        description: >-
          backend: sim (simulated joint control), ros2 (MCAP of JointTrajectory), ros1 (bag
          for ROS 1 katana_driver) or mujoco (the pick in physics: lifted? held?)
        enum: [sim, ros2, ros1, mujoco]
        default: sim
      tool_length_mm:
        description: mounted hand's length, wrist-roll flange to the finger tips, along the roll axis
        type: number
        minimum: 0
        default: 90.0
      grasp_height_mm:
        description: finger tips above the plate at the pre-grasp and at the put-down
        type: number
        default: 5.0
      approach_height_mm:
        description: approach point above the pre-grasp (straight-line descend from it)
        type: number
        minimum: 0
        default: 40.0
      lift_height_mm:
        description: lift above the plate before the carry (straight-line lift)
        type: number
        minimum: 0
        default: 40.0
      place:
        description: where a shape-set object (centred at the origin) goes on the plate, arm base frame
        type: object
        default: {}
        properties:
          x_mm: {type: number, default: 250.0, description: x in the arm base frame}
          y_mm: {type: number, default: 0.0, description: y in the arm base frame}
          theta_rad: {type: number, default: 0.0, description: yaw of the object frame}
      goal:
        description: formation pose where the object is put down, arm base frame
        type: object
        default: {}
        properties:
          x_mm: {type: number, default: 200.0, description: x in the arm base frame}
          y_mm: {type: number, default: -200.0, description: y in the arm base frame}
          theta_rad: {type: number, default: 0.0, description: formation yaw at the put-down}
      velocity_scale:
        description: fraction of katana_driver's joint velocity limits the trajectory uses
        type: number
        minimum: 0.01
        maximum: 1
        default: 0.5
      acceleration_rad_s2:
        description: joint acceleration limit of the trajectory
        type: number
        minimum: 0.01
        default: 1.5
      control_rate_hz:
        description: control rate of the sim driver (the KNI cycle is 10 ms)
        type: number
        exclusiveMinimum: 0
        default: 100.0
      urdf:
        description: URDF drawn as the arm in Rerun when the file exists (else the own link model)
        type: [string, "null"]
        default: ../shared/data/katana/katana_450_6m90a.urdf
      physics:
        description: >-
          the mujoco driver's object, hand and contact settings (passed as `--physics`); the
          contact defaults are what holding an object needs, MuJoCo's own let it creep
        type: object
        default: {}
        additionalProperties: false
        properties:
          timestep_s:
            description: integration step; 1-2 ms resolves finger contacts at 40 mm/s
            type: number
            exclusiveMinimum: 0
            maximum: 0.01
            default: 0.002
          cone:
            description: >-
              friction cone; elliptic, because the pyramidal cone's facets let a held object
              creep (MuJoCo's default is pyramidal)
            enum: [elliptic, pyramidal]
            default: elliptic
          impratio:
            description: >-
              frictional/normal impedance ratio; about 10 makes static friction hold a
              sustained load (the default 1 lets a squeezed object slide 2-5 mm in a 1 s hold)
            type: number
            minimum: 1
            default: 10.0
          solref_time_s:
            description: >-
              contact stiffness time constant, at least twice the timestep (stiffer contacts
              penetrate less; MuJoCo's default 0.02 s is soft enough to let a grasp sag)
            type: number
            exclusiveMinimum: 0
            default: 0.004
          solref_damping:
            description: contact damping ratio (1 = critical, no bounce)
            type: number
            exclusiveMinimum: 0
            default: 1.0
          condim:
            description: contact dimension; 4 adds torsional friction so a pinched object does not spin about the finger normal
            enum: [3, 4, 6]
            default: 4
          friction:
            description: >-
              sliding friction μ of every contact; an assumption for wood or plastic on
              rubber-coated poles (the antipodal planner uses a conservative 0.4)
            type: number
            exclusiveMinimum: 0
            default: 0.5
          torsional_friction_m:
            description: torsional friction (m) of condim 4 contacts
            type: number
            minimum: 0
            default: 0.001
          noslip_iterations:
            description: >-
              iterations of MuJoCo's noslip solver (0 = off, MuJoCo's default); without it
              soft friction lets a held object creep about 1 mm/s in the hand below the
              friction limit (benchmarks/slip_persistence.py --noslip 0)
            type: integer
            minimum: 0
            maximum: 1000
            default: 10
          object_height_mm:
            description: extrusion height of the object; an assumption (the paper gives none)
            type: number
            exclusiveMinimum: 0
            default: 30.0
          density_kg_m3:
            description: object density (mass = area x height x density); an assumption, wood
            type: number
            exclusiveMinimum: 0
            default: 700.0
          force_limit_n:
            description: >-
              the hand actuator's force limit on the width (the squeeze force per side); an
              assumption, the SCHUNK RH707's rated force was not found
            type: number
            exclusiveMinimum: 0
            default: 20.0
          finger_length_mm:
            description: pole length from the tips up; an assumption covering a 30 mm object from 5 mm above the plate
            type: number
            exclusiveMinimum: 0
            default: 40.0
          overtravel_mm:
            description: >-
              the squeeze is commanded this far past the grasp width, so the position-controlled
              hand presses with its force limit instead of stopping at first touch
            type: number
            minimum: 0
            default: 10.0
          hold_s:
            description: rest at the top of the lift over which slip is measured
            type: number
            exclusiveMinimum: 0
            maximum: 60
            default: 1.0
          sample_hz:
            description: rate of the recorded states, physics_states.parquet and the Rerun log
            type: number
            exclusiveMinimum: 0
            default: 100.0
          lift_tolerance_mm:
            description: lifted when the object rose with the hand to within this over the lift
            type: number
            exclusiveMinimum: 0
            default: 5.0
          slip_tolerance_mm:
            description: held when lifted and the object moved at most this in the hand during the hold
            type: number
            exclusiveMinimum: 0
            default: 1.0
  robustness:
    description: >-
      robustness of grasping by caging under SR4000 noise against an antipodal baseline;
      n_b and the θ boxes come from grid
    type: object
    default: {}
    properties:
      demo_objects:
        description: demo objects (75 mm circle), any of box, octagon, triangle, concave_l, concave_u
        type: array
        items: {enum: [box, octagon, triangle, concave_l, concave_u]}
        default: [box, octagon, triangle, concave_l, concave_u]
      random_per_group:
        description: random shapes (Alg. 1) of each group a, b, c, fitted to shapes.diameter_mm
        type: integer
        minimum: 0
        maximum: 1000
        default: 2
      random_seed:
        description: seed of the random shapes (indices 0.. of each group's stream)
        type: integer
        default: 8
      mpeg7_shapes:
        description: MPEG-7 shapes, one per class, from a seeded permutation of shapes.mpeg7_dir
        type: integer
        minimum: 0
        maximum: 1400
        default: 4
      mpeg7_seed:
        description: seed of the MPEG-7 pick
        type: integer
        default: 8
      captures:
        description: captures (object poses) per object, shared by every condition
        type: integer
        minimum: 1
        maximum: 1000
        default: 1
      noise_levels:
        description: SR4000 noise scales of the shape condition (1 - the datasheet figures)
        type: array
        items: {type: number, minimum: 0}
        minItems: 1
        default: [0.0, 1.0, 2.0]
      pose_errors_mm:
        description: levels e of the pose condition (rigid error in a disc of radius e mm and ±e degrees, true shape)
        type: array
        items: {type: number, minimum: 0}
        minItems: 1
        default: [0.0, 2.0, 4.0, 7.0]
      combined_level:
        description: SR4000 noise scale of the combined condition (with the control error)
        type: number
        minimum: 0
        default: 1.0
      physics:
        description: score every trial by a MuJoCo pick too (lifted and held)
        type: boolean
        default: true
      n_boot:
        description: bootstrap resamples of the object-clustered intervals
        type: integer
        minimum: 100
        maximum: 100000
        default: 2000
      min_success:
        description: >-
          caging_chance accepts a plan when the lower end of the 95 % Wilson interval of its
          estimated success is at least this
        type: number
        minimum: 0
        maximum: 1
        default: 0.9
      chance_samples:
        description: caging_chance ranks its candidates on this many outline samples (K)
        type: integer
        minimum: 1
        maximum: 10000
        default: 32
      chance_confirm:
        description: fresh outline samples caging_chance's estimate of the chosen plan rests on
        type: integer
        minimum: 1
        maximum: 10000
        default: 384
      chance_physics_candidates:
        description: >-
          caging_chance simulates this many of its best-ranked candidates in MuJoCo and takes
          the first that holds on all its checked samples (0: no check)
        type: integer
        minimum: 0
        maximum: 100
        default: 4
      chance_physics_samples:
        description: ranking samples each checked candidate is simulated on
        type: integer
        minimum: 1
        maximum: 100
        default: 8
      chance_physics_alpha:
        description: >-
          level of the check's one-sided binomial test: a choice whose MuJoCo holds reject
          success >= min_success at this level is refused (1: refused at any slip)
        type: number
        exclusiveMinimum: 0
        maximum: 1
        default: 0.05
      control_error_mm:
        description: bound of the uniform control error in x and in y of the combined condition
        type: number
        minimum: 0
        default: 2.0
      control_error_deg:
        description: bound of the uniform control error in θ (degrees)
        type: number
        minimum: 0
        default: 2.0
      pose_jitter_mm:
        description: object centre drawn uniformly within this of (300, 0) mm; θ uniform
        type: number
        minimum: 0
        default: 10.0
      frames:
        description: frames per simulated capture (fused by perception; >= 2 for perception's error bound)
        type: integer
        minimum: 1
        maximum: 1000
        default: 20
      refine_outline:
        description: >-
          perceive with the model-based outline refinement (it models the same simulator that
          makes the captures: compare on the point sensor, docs/capture.md)
        type: boolean
        default: false
      width_step_mm:
        description: step between the caging hands' open widths
        type: number
        exclusiveMinimum: 0
        default: 2.0
      friction:
        description: friction coefficient μ of the antipodal baseline
        type: number
        exclusiveMinimum: 0
        default: 0.4
      approach_margin_mm:
        description: antipodal jaw clearance beyond each contact at approach
        type: number
        minimum: 0
        default: 5.0
      antipodal_theta_step_deg:
        description: direction step of the antipodal planner's closing lines
        type: number
        exclusiveMinimum: 0
        default: 5.0
      antipodal_offset_step_mm:
        description: offset step of the antipodal planner's closing lines
        type: number
        exclusiveMinimum: 0
        default: 2.0
      grid_boxes_xy:
        description: C-space boxes along x and y (the cell stays about 1.33 mm, as 150 over ±100 mm)
        type: integer
        minimum: 4
        default: 196
      grid_extent_mm:
        description: C-space half-width (large enough for an 80 mm shape off its centroid plus the open hand)
        type: number
        exclusiveMinimum: 0
        default: 130.0
      seed:
        description: seed of poses, control errors, captures and random configurations
        type: integer
        default: 0
      max_failure_logs:
        description: failed trials per object logged to results/rerun/robustness/{item}.rrd
        type: integer
        minimum: 0
        default: 60
  robustness_full:
    description: >-
      overrides of the robustness section for target robustness_full (results/robustness_full/):
      the full object set
    type: object
    default: {}
    properties:
      random_per_group: {type: integer, minimum: 0, maximum: 1000, default: 30, description: random shapes per group a, b, c}
      mpeg7_shapes: {type: integer, minimum: 0, maximum: 1400, default: 60, description: MPEG-7 shapes, one per class}
      captures: {type: integer, minimum: 1, maximum: 1000, default: 1, description: captures per object}
  robustness_refined:
    description: >-
      overrides of the robustness section for target robustness_refined
      (results/robustness_refined/): the default set, perceived with the model-based outline fit
    type: object
    default: {}
    properties:
      refine_outline: {type: boolean, default: true, description: perceive with the outline fit}
  robustness_full_refined:
    description: >-
      overrides of the robustness section for target robustness_full_refined
      (results/robustness_full_refined/), applied after those of robustness_full and
      robustness_refined: the full set perceived with the outline fit
    type: object
    default: {}
