"""The named bad-input cases of `tests/test_bad_input.py`, by verb and class.

Each case is (arguments with {i} = the inputs folder, {o} = the output folder and {plan} = a
good plan; a pattern the one error line must hold). The case's name starts with its verb.
"""

# (verb, arguments with {i} = inputs and {o} = output folder, pattern the message must hold)
CASES = {
    # undecodable and overflowing input files
    "cage-decode": ("cage --polygon {i}/garbage.bin --formation 60,50", r"garbage\.bin: not UTF-8"),
    "cage-overflow": ("cage --polygon {i}/overflow.json --formation 60,50", "overflow.json"),
    "plan-decode": ("plan --polygon {i}/garbage.bin --out {o}/p.json", "not UTF-8"),
    "cspace-decode": ("cspace --polygon {i}/garbage.bin --out {o}/m.npz", "not UTF-8"),
    "cspace-overflow": ("cspace --polygon {i}/overflow.json --out {o}/m.npz", "overflow.json"),
    "capture-decode": ("capture simulate --polygon {i}/garbage.bin --out {o}/c.mcap", "UTF-8"),
    "perceive-decode": ("perceive --capture {i}/garbage.bin --out {o}/p.json", "garbage.bin"),
    "perceive-calibration-decode": (
        "perceive --capture {i}/capture.mcap --calibration {i}/garbage.bin --out {o}/p.json",
        r"garbage\.bin: not UTF-8",
    ),
    "replay-decode": ("replay --plan {i}/garbage.bin --driver sim --out {o}", "garbage.bin"),
    "study-decode": (
        "study run --shapes {i}/set.parquet --formations {i}/garbage.bin --out {o}/s.parquet",
        "garbage.bin",
    ),
    "robustness-decode": (
        "robustness run --objects {i}/garbage.bin --object o --out {o}/t.parquet",
        "garbage.bin",
    ),
    # polygons that are no simple outline with area
    "cage-bool-coordinates": ("cage --polygon {i}/bools.json --formation 60,50", "numbers"),
    "cage-self-crossing": ("cage --polygon {i}/crossing.json --formation 60,50", "cross"),
    "cage-huge-coordinates": ("cage --polygon {i}/huge.json --formation 60,50", "too small"),
    # options out of range or that would not fit in memory
    "cage-grid-memory": (
        "cage --polygon {i}/square.json --formation 60,50 --grid 10000,10000,10000",
        "grid 10000 × 10000 × 10000 boxes needs about",
    ),
    "cage-finger-radius": (
        "cage --polygon {i}/square.json --formation 60,50 --finger-radius 1e6",
        "too small",
    ),
    "cage-extent-tiny": ("cage --polygon {i}/square.json --formation 60,50 --extent 1e-9", "small"),
    "cage-extent-coarse": (
        "cage --polygon {i}/disk.json --formation 60,50 --extent 1e9",
        "box side .* is not smaller than the formation",
    ),
    "cage-nb-negative": ("cage --polygon {i}/square.json --formation 60,50 --nb=-5", "n_b"),
    "plan-width-step-memory": (
        "plan --polygon {i}/square.json --out {o}/p.json --width-step 0.001",
        r"width_step_mm = 0\.001.*needs about",
    ),
    "plan-width-step-zero": ("plan --polygon {i}/square.json --out {o}/p.json --width-step 0", ">"),
    "cspace-width-range": (
        "cspace --polygon {i}/square.json --out {o}/m.npz --width-range 80,10",
        "width",
    ),
    "cspace-self-crossing": ("cspace --polygon {i}/crossing.json --out {o}/m.npz", "cross"),
    "cspace-bool-coordinates": ("cspace --polygon {i}/bools.json --out {o}/m.npz", "numbers"),
    "cspace-grid-memory": (
        "cspace --polygon {i}/square.json --out {o}/m.npz --grid 5000,5000,5000",
        "grid 5000 × 5000 × 5000 boxes needs about",
    ),
    "cspace-width-step-memory": (
        "cspace --polygon {i}/square.json --out {o}/m.npz --width-step 0.0001",
        r"width_step_mm = 0\.0001.*needs about",
    ),
    "cspace-width-step-negative": (
        "cspace --polygon {i}/square.json --out {o}/m.npz --width-step=-2",
        "width_step_mm",
    ),
    "cspace-fixed-distance-nan": (
        "cspace --polygon {i}/square.json --out {o}/m.npz --fixed-distance nan",
        "fixed_distance_mm",
    ),
    "cspace-finger-radius-negative": (
        "cspace --polygon {i}/square.json --out {o}/m.npz --finger-radius=-1",
        "finger_radius_mm",
    ),
    "cspace-extent-coarse": (
        "cspace --polygon {i}/disk.json --out {o}/m.npz --extent 1e9",
        "box side .* is not smaller than the formation",
    ),
    "cspace-options-json": (
        "cspace --polygon {i}/square.json --out {o}/m.npz --options {{broken",
        "--options",
    ),
    "cspace-options-unknown-key": (
        'cspace --polygon {i}/square.json --out {o}/m.npz --options {{"plan":{{"widht_mm":1}}}}',
        "widht_mm",
    ),
    "cspace-out-is-folder": ("cspace --polygon {i}/square.json --out {o}", "is a folder"),
    "capture-height-nan": (
        "capture simulate --polygon {i}/square.json --out {o}/c.mcap --height nan",
        "--height: nan is out of range; valid: a finite number > 0 mm",
    ),
    "capture-frames-zero": (
        "capture simulate --polygon {i}/square.json --out {o}/c.mcap --frames 0",
        r"--frames: 0 is out of range; valid: an integer 1\.\.1000000000",
    ),
    "perceive-target-negative": (
        "perceive --capture {i}/capture.mcap --out {o}/p.json --target=-1",
        "capture.target",
    ),
    "perceive-max-diameter-nan": (
        "perceive --capture {i}/capture.mcap --out {o}/p.json --max-diameter nan",
        "max_diameter_mm",
    ),
    "replay-control-rate-memory": (
        "replay --plan {plan} --driver sim --out {o} --control-rate 1e7",
        r"control rate 1e\+07 Hz .* needs about",
    ),
    "replay-grasp-below-plate": (
        "replay --plan {plan} --driver sim --out {o} --grasp-height -50",
        "grasp_height_mm = -50",
    ),
    "replay-velocity-nan": ("replay --plan {plan} --driver sim --out {o} --velocity-scale nan", ""),
    "shapes-random-none": (
        "shapes random --group a --n 0 --seed 1 --out {o}/s.parquet",
        r"random_shapes = 0 is out of range; valid: 1\.\.1000000",
    ),
    "shapes-random-diameter-nan": (
        "shapes random --group a --n 3 --seed 1 --diameter nan --out {o}/s.parquet",
        "diameter_mm: expected a finite number",
    ),
    "shapes-mpeg7-none": (
        "shapes mpeg7 --dir {i} --n 0 --out {o}/s.parquet",
        "shapes.mpeg7_shapes = 0",
    ),
    "study-sweep-memory": (
        "study formations --sweep 10,80,0.0001 --out {o}/f.json",
        r"step_mm = 0\.0001.*needs about",
    ),
    "study-widths-nan": ("study formations --widths=-5,nan --out {o}/f.json", "finite"),
    "study-widths-negative": ("study formations --widths=-5,10 --out {o}/f.json", "widths_mm"),
    "study-widths-empty": ("study formations --widths , --out {o}/f.json", "widths_mm"),
    "robustness-captures-zero": (
        "robustness run --objects {i}/objects_x.json --object o --captures 0 --out {o}/t.parquet",
        "captures",
    ),
    "robustness-objects-negative": (
        "robustness objects --random-per-group -1 --out {o}/o.json",
        "random_per_group",
    ),
    # plans that do not fit their hand, and malformed fields in every file a verb reads
    "replay-hand-string": (
        "replay --plan {i}/plan_hand_string.json --driver sim --out {o}",
        "hand",
    ),
    "replay-no-hand": ("replay --plan {i}/plan_no_hand.json --driver sim --out {o}", "'hand'"),
    "replay-too-wide": (
        "replay --plan {i}/plan_too_wide.json --driver sim --out {o}",
        r"width_mm = 1000 is outside the hand's width range; valid: 10\.\.80 mm",
    ),
    "replay-grasp-opens": (
        "replay --plan {i}/plan_grasp_opens.json --driver sim --out {o}",
        "must close from the pre-grasp",
    ),
    "replay-nan-theta": (
        "replay --plan {i}/plan_nan_theta.json --driver sim --out {o}",
        "pregrasp.theta_rad: a number is NaN",
    ),
    "study-formation-field": (
        "study run --shapes {i}/set.parquet --formations {i}/formations_abc.json "
        "--out {o}/s.parquet",
        "w_mm",
    ),
    "study-shape-metadata": (
        "study run --shapes {i}/broken_meta.parquet --formations {i}/formations.json "
        "--out {o}/s.parquet",
        r"broken_meta\.parquet: shape-set metadata is not valid JSON",
    ),
    "robustness-object-height": (
        "robustness run --objects {i}/objects_x.json --object o --out {o}/t.parquet",
        "height_mm = 'x'",
    ),
    "plan-cspace-empty": (
        "plan --polygon {i}/square.json --cspace {i}/empty.npz --out {o}/p.json",
        r"empty\.npz: not a cagepipe C-space map",
    ),
    "plan-cspace-truncated": (
        "plan --polygon {i}/square.json --cspace {i}/truncated.npz --out {o}/p.json",
        r"truncated\.npz: not a cagepipe C-space map",
    ),
    "plan-cspace-garbage": (
        "plan --polygon {i}/square.json --cspace {i}/garbage.bin --out {o}/p.json",
        "not a cagepipe C-space map",
    ),
    "perceive-bad-schema": (
        "perceive --capture {i}/bad_schema.mcap --out {o}/p.json",
        "schema or message .* cannot be decoded",
    ),
    # no target: no polygon and no Rerun log
    "perceive-empty-table": (
        "perceive --capture {i}/empty_table.mcap --out {o}/new.json --rerun {o}/new.rrd",
        "no target",
    ),
    # outputs that cannot be written: a folder, under a file, nowhere; nothing clobbered
    "plan-out-is-folder": ("plan --polygon {i}/square.json --out {o}", "is a folder"),
    "plan-rerun-under-file": (
        "plan --polygon {i}/square.json --out {o}/p.json --rerun {o}/p.json/x.rrd "
        "--grid 50,50,24 --width-step 10",
        "p.json",
    ),
    "cspace-out-under-file": (
        "cspace --polygon {i}/square.json --out {o}/m.npz/m.npz --grid 40,40,16",
        "m.npz",
    ),
    "capture-out-nowhere": (
        "capture simulate --polygon {i}/square.json --out /proc/c.mcap",
        r"/proc/c\.mcap: cannot write",
    ),
    "shapes-out-is-folder": ("shapes random --group a --n 3 --seed 1 --out {o}", "is a folder"),
    "replay-out-under-file": ("replay --plan {plan} --driver sim --out {o}/p.json", "p.json"),
    "replay-rerun-under-file": (
        "replay --plan {plan} --driver sim --out {o} --rerun {o}/r.rrd/x.rrd",
        "r.rrd",
    ),
    "study-out-under-file": ("study formations --out {o}/f.json/f.json", "f.json"),
    "perceive-rerun-nowhere": (
        "perceive --capture {i}/capture.mcap --out {o}/p.json --rerun /proc/x.rrd",
        "/proc/x.rrd",
    ),
    # --- round two: numbers (non-finite, negative, zero, huge, not integral) -----------------
    "cage-formation-negative": ("cage --polygon {i}/square.json --formation=-60,50", "--formation"),
    "cage-formation-nan": ("cage --polygon {i}/square.json --formation nan,50", "--formation"),
    "cage-finger-radius-nan": (
        "cage --polygon {i}/square.json --formation 60,50 --finger-radius nan",
        r"--finger-radius: nan is out of range; valid: a finite number 0\.\.1e\+06 mm",
    ),
    "cage-grid-not-integral": (
        "cage --polygon {i}/square.json --formation 60,50 --grid 60.5,60,24",
        "--grid",
    ),
    "cage-options-nb-fraction": (
        'cage --polygon {i}/square.json --formation 60,50 --options {{"grid":{{"n_b_boxes":2.5}}}}',
        r"grid\.n_b_boxes: expected an integer",
    ),
    "cage-options-integer-nan": (
        'cage --polygon {i}/square.json --formation 60,50 --options {{"grid":{{"nx_boxes":NaN}}}}',
        r"grid\.nx_boxes: expected an integer, got nan",
    ),
    "cage-grid-400-digits": (
        "cage --polygon {i}/square.json --formation 60,50 --grid 1" + "0" * 400 + ",40,16",
        r"grid\.nx_boxes: an integer of 401 digits is out of range",
    ),
    "shapes-random-n-400-digits": (
        "shapes random --group a --n 1" + "0" * 400 + " --out {o}/s.parquet",
        r"shapes\.random_shapes: an integer of 401 digits is out of range",
    ),
    "capture-seed-negative": (
        "capture simulate --polygon {i}/square.json --out {o}/c.mcap --seed=-1",
        r"--seed: -1 is out of range; valid: an integer 0\.\.4294967295",
    ),
    "capture-camera-height-zero": (
        "capture simulate --polygon {i}/square.json --out {o}/c.mcap --camera-height 0",
        "--camera-height",
    ),
    "capture-zstd-level-huge": (
        "capture simulate --polygon {i}/square.json --out {o}/c.mcap --zstd-level 99",
        r"--zstd-level: 99 is out of range; valid: an integer 1\.\.22",
    ),
    "capture-pose-nan": (
        "capture simulate --polygon {i}/square.json --out {o}/c.mcap --pose 300,nan,0",
        "--pose",
    ),
    "capture-rate-inf": (
        "capture simulate --polygon {i}/square.json --out {o}/c.mcap --rate inf",
        "--rate",
    ),
    "cspace-extent-inf": (
        "cspace --polygon {i}/square.json --out {o}/m.npz --extent inf",
        "finite",
    ),
    "perceive-seed-negative": (
        "perceive --capture {i}/capture.mcap --out {o}/p.json "
        '--options {{"capture":{{"seed":-1}}}}',
        r"capture\.seed = -1 is out of range; valid: an integer 0\.\.4294967295",
    ),
    "plan-nb-fraction": ("plan --polygon {i}/square.json --out {o}/p.json --nb 2.5", "--nb"),
    "replay-physics-friction-nan": (
        "replay --plan {plan} --driver mujoco --out {o} --physics friction=nan",
        r"replay\.physics: friction must be > 0",
    ),
    "replay-place-nan": (
        "replay --plan {plan} --driver sim --out {o} --place 250,nan,0",
        "--place",
    ),
    "shapes-random-seed-negative": (
        "shapes random --group a --n 3 --seed=-3 --out {o}/s.parquet",
        r"--seed: -3 is out of range",
    ),
    "shapes-random-n-huge": (
        "shapes random --group a --n 10000000000 --seed 1 --out {o}/s.parquet",
        r"shapes\.random_shapes = 10000000000 is out of range; valid: 1\.\.1000000",
    ),
    "shapes-mpeg7-n-huge": (
        "shapes mpeg7 --dir {i} --n 5000 --out {o}/s.parquet",
        r"shapes\.mpeg7_shapes = 5000 is out of range; valid: 1\.\.1400",
    ),
    "study-run-shard-negative": (
        "study run --shapes {i}/set.parquet --formations {i}/formations.json --shard=-1 "
        "--out {o}/s.parquet",
        r"--shard: -1 is out of range",
    ),
    "study-run-sample-zero": (
        "study run --shapes {i}/set.parquet --formations {i}/formations.json --sample 0 "
        "--out {o}/s.parquet",
        "--sample",
    ),
    "study-certify-seed-negative": (
        "study certify --shards {i}/set.parquet --shapes {i}/set.parquet "
        "--formations {i}/formations.json --seed=-1 --out {o}/s.parquet",
        "--seed",
    ),
    "study-sweep-seed-negative": (
        'study formations --out {o}/f.json --options {{"study":{{"sweep":{{"seed":-1}}}}}}',
        r"study\.sweep\.seed = -1",
    ),
    "robustness-seed-negative": (
        "robustness run --objects {i}/objects_x.json --object o --seed=-1 --out {o}/t.parquet",
        "--seed",
    ),
    "robustness-objects-diameter-negative": (
        "robustness objects --diameter=-80 --out {o}/o.json",
        "--diameter",
    ),
    "robustness-summarise-n-boot-small": (
        "robustness summarise --trials {i}/set.parquet --out-dir {o} --n-boot 5",
        r"--n-boot: 5 is out of range; valid: an integer 100\.\.100000$",
    ),
    # --- round two: lists and ids (empty, duplicated, negative sizes) -----------------------
    "study-formations-none": (
        "study run --shapes {i}/set.parquet --formations {i}/formations_none.json "
        "--out {o}/s.parquet",
        "no formations",
    ),
    "study-formations-twice": (
        "study run --shapes {i}/set.parquet --formations {i}/formations_twice.json "
        "--out {o}/s.parquet",
        "formation id 'basic-w48-h30' is repeated",
    ),
    "study-formations-negative-diameter": (
        "study run --shapes {i}/set.parquet --formations {i}/formations_negative_diameter.json "
        "--out {o}/s.parquet",
        r"diameter_mm: -80\.0 is less than or equal to the minimum of 0",
    ),
    "study-widths-twice": (
        "study formations --widths 16,32,16 --out {o}/f.json",
        r"study\.widths_mm = \[16\.0, 32\.0, 16\.0\] repeats 16\.0",
    ),
    "study-shapes-diameter-negative": (
        'study formations --out {o}/f.json --options {{"shapes":{{"diameter_mm":-80}}}}',
        "diameter_mm = -80",
    ),
    "robustness-objects-none": (
        "robustness objects --demo , --random-per-group 0 --mpeg7 0 --out {o}/o.json",
        "no objects",
    ),
    "robustness-run-objects-none": (
        "robustness run --objects {i}/objects_none.json --object o --out {o}/t.parquet",
        "no objects",
    ),
    "robustness-run-objects-twice": (
        "robustness run --objects {i}/objects_twice.json --object o --out {o}/t.parquet",
        "object id 'o' is repeated",
    ),
    "robustness-noise-levels-twice": (
        "robustness run --objects {i}/objects_x.json --object o --noise-levels 0,1,1 "
        "--out {o}/t.parquet",
        r"robustness\.noise_levels = \[0\.0, 1\.0, 1\.0\] repeats 1\.0",
    ),
    "robustness-objects-demo-twice": (
        "robustness objects --demo box,box --out {o}/o.json",
        "demo_objects = .* repeats 'box'",
    ),
    "robustness-noise-levels-empty": (
        "robustness run --objects {i}/objects_x.json --object o --noise-levels , "
        "--out {o}/t.parquet",
        "noise_levels",
    ),
    # --- round two: transforms (quaternions, rigid frames) ----------------------------------
    "perceive-calibration-zero-quaternion": (
        "perceive --capture {i}/capture.mcap --calibration {i}/calibration_zero_quaternion.yaml "
        "--out {o}/p.json",
        r"rotation_xyzw of frame swissranger in base_link: .* has norm 0",
    ),
    "perceive-calibration-scaled-quaternion": (
        "perceive --capture {i}/capture.mcap --calibration {i}/calibration_scaled_quaternion.yaml"
        " --out {o}/p.json",
        "has norm 2; valid: a unit quaternion",
    ),
    "perceive-tf-zero-quaternion": (
        "perceive --capture {i}/zero_tf.mcap --out {o}/p.json",
        r"zero_tf\.mcap: tf base_link -> swissranger: .* has norm 0",
    ),
    "replay-plan-scaled-frame": (
        "replay --plan {i}/plan_scaled_frame.json --driver sim --out {o}",
        r"frames\.T_base_table: the rotation is not orthonormal \(column norms 2, 2, 2",
    ),
    "replay-plan-sheared-frame": (
        "replay --plan {i}/plan_sheared_frame.json --driver sim --out {o}",
        "not orthonormal",
    ),
    "replay-plan-mirrored-frame": (
        "replay --plan {i}/plan_mirrored_frame.json --driver sim --out {o}",
        "det -1",
    ),
    # --- round two: conflicts between a flag and a file -------------------------------------
    "plan-cspace-finger-radius": (
        "plan --polygon {i}/square.json --cspace {i}/maps.npz --out {o}/p.json --finger-radius 3",
        "--finger-radius 3: redundant with --cspace .*maps.npz, whose maps were made with 5",
    ),
    "plan-cspace-grid": (
        "plan --polygon {i}/square.json --cspace {i}/maps.npz --out {o}/p.json --grid 50,50,16",
        "--grid 50,50,16: redundant .* made with 40,40,16",
    ),
    "plan-cspace-nb": (
        "plan --polygon {i}/square.json --cspace {i}/maps.npz --out {o}/p.json --nb 30",
        "--nb 30: redundant .* made with 25",
    ),
    "plan-cspace-hand-config": (
        "plan --polygon {i}/square.json --cspace {i}/maps.npz --out {o}/p.json "
        '--options {{"hand":{{"fixed_distance_mm":20}},"grid":{{"nx_boxes":40,"ny_boxes":40,'
        '"ntheta_boxes":16}}}}',
        r"hand\.fixed_distance_mm = 20 contradicts --cspace .*maps\.npz, made with 30",
    ),
    "replay-polygon-and-plan-frames": (
        "replay --plan {i}/plan_placed_frame.json --polygon {i}/pose.json --driver sim --out {o}",
        r"--polygon .*pose\.json: redundant with .*frames\.T_base_table \(table origin at 250, 0",
    ),
    "replay-object-and-truth": (
        "replay --plan {plan} --driver mujoco --object {i}/square.json --truth {i}/capture.mcap "
        "--out {o}",
        "both give the true object",
    ),
    "perceive-topic-missing": (
        "perceive --capture {i}/capture.mcap --topic /camera/points --out {o}/p.json",
        "--topic /camera/points is not in the capture; its topics: /swissranger/",
    ),
    # --- round two: messages of one line (parsers, usage) -----------------------------------
    "perceive-calibration-yaml": (
        "perceive --capture {i}/capture.mcap --calibration {i}/calibration_broken.yaml "
        "--out {o}/p.json",
        r"calibration_broken\.yaml: not valid YAML \(.*; .*line",
    ),
    "cage-unknown-flag": (
        "cage --polygon {i}/square.json --formation 60,50 --bogus 1",
        "unrecognized arguments: --bogus",
    ),
    "plan-missing-out": ("plan --polygon {i}/square.json", "required: --out"),
    # --- round two: size limits ---------------------------------------------------------------
    "cage-many-vertices": (
        "cage --polygon {i}/many_vertices.json --formation 60,50",
        "200000 vertices is more than the limit of 5000",
    ),
    "plan-many-vertices": (
        "plan --polygon {i}/many_vertices.json --out {o}/p.json",
        "200000 vertices is more than the limit of 5000",
    ),
    "cspace-many-vertices": (
        "cspace --polygon {i}/many_vertices.json --out {o}/m.npz",
        "200000 vertices",
    ),
    "capture-many-vertices": (
        "capture simulate --polygon {i}/many_vertices.json --out {o}/c.mcap",
        "200000 vertices",
    ),
    "perceive-capture-memory": (
        "perceive --capture {i}/huge_capture.mcap --out {o}/p.json",
        r"huge_capture\.mcap: capture of 1\.074e\+09 MiB uncompressed needs about 2\.05e\+03 TiB",
    ),
    "replay-truth-capture-memory": (
        "replay --plan {plan} --driver mujoco --truth {i}/huge_capture.mcap --out {o}",
        r"huge_capture\.mcap: capture of 1\.074e\+09 MiB uncompressed needs about",
    ),
    "capture-frames-memory": (
        "capture simulate --polygon {i}/square.json --out {o}/c.mcap --frames 100000000",
        "100000000 frames needs about",
    ),
    # --- round two: upper bounds on counts and durations that would hang or exhaust memory ---
    "robustness-captures-huge": (
        "robustness run --objects {i}/objects_x.json --object o --captures 5000 "
        "--out {o}/t.parquet",
        r"robustness\.captures = 5000 is out of range; valid: 1\.\.1000",
    ),
    "robustness-frames-huge": (
        "robustness run --objects {i}/objects_x.json --object o --frames 100000 "
        "--out {o}/t.parquet",
        r"robustness\.frames = 100000 is out of range; valid: 1\.\.1000",
    ),
    "robustness-chance-samples-huge": (
        "robustness run --objects {i}/objects_x.json --object o --out {o}/t.parquet "
        '--options {{"robustness":{{"chance_samples":1000000}}}}',
        r"robustness\.chance_samples = 1000000 is out of range; valid: 1\.\.10000",
    ),
    "robustness-chance-confirm-huge": (
        "robustness run --objects {i}/objects_x.json --object o --out {o}/t.parquet "
        '--options {{"robustness":{{"chance_confirm":1000000000}}}}',
        r"robustness\.chance_confirm = 1000000000 is out of range; valid: 1\.\.10000",
    ),
    "robustness-n-boot-huge": (
        "robustness run --objects {i}/objects_x.json --object o --out {o}/t.parquet "
        '--options {{"robustness":{{"n_boot":1000000000}}}}',
        r"robustness\.n_boot = 1000000000 is out of range; valid: 100\.\.100000",
    ),
    "robustness-summarise-n-boot-huge": (
        "robustness summarise --trials {i}/set.parquet --out-dir {o} --n-boot 1000000000",
        r"--n-boot: 1000000000 is out of range; valid: an integer 100\.\.100000",
    ),
    "robustness-objects-random-per-group-huge": (
        "robustness objects --random-per-group 1000000000 --out {o}/o.json",
        r"robustness\.random_per_group = 1000000000 is out of range; valid: 0\.\.1000",
    ),
    "robustness-objects-mpeg7-huge": (
        "robustness objects --mpeg7 5000 --out {o}/o.json",
        r"robustness\.mpeg7_shapes = 5000 is out of range; valid: 0\.\.1400",
    ),
    "plan-chance-samples-huge": (
        'plan --polygon {i}/square.json --out {o}/p.json --options {{"plan":{{"chance_samples":'
        "10000000}}}}",
        r"plan\.chance_samples = 10000000 is out of range; valid: 1\.\.10000",
    ),
    "replay-physics-hold-huge": (
        "replay --plan {plan} --driver mujoco --out {o} --physics hold_s=1e9",
        r"replay\.physics: hold_s = 1e\+09 is out of range; valid: > 0 and <= 60 s",
    ),
    "replay-physics-timestep-tiny": (
        "replay --plan {plan} --driver mujoco --out {o} "
        "--physics timestep_s=1e-9,solref_time_s=1e-8",
        r"timestep_s = 1e-09 is .* steps, more than the limit of 1000000",
    ),
    "replay-velocity-scale-tiny": (
        "replay --plan {plan} --driver sim --out {o} --velocity-scale 1e-9",
        r"replay\.velocity_scale = 1e-09 is out of range; valid: 0\.01\.\.1",
    ),
    "replay-acceleration-tiny": (
        "replay --plan {plan} --driver sim --out {o} --acceleration 1e-9",
        r"replay\.acceleration_rad_s2 = 1e-09 is out of range; valid: >= 0\.01 rad/s²",
    ),
}
