# The real-time edge node (tissuetrack run). Relative paths are relative to this file; every value
# has a unit and a default; unknown keys are errors. Described in deploy/edge-node/README.md.
node:
  tissue: auto              # auto: the recording's scene (truth/truth.yaml), else kidney
  model: ""                 # prepared model file (.ttm); "": phantoms/<tissue>.off prepared once into the cache
  label_model: ""           # "": labels/<tissue>.yaml; missing file: labels UNKNOWN ("no label model")
  board: ""                 # "": the recording's board.yaml, else board.yaml
  tasks: tasks.yaml         # task table: base tick, rate groups, budgets
  vision: vision.yaml       # pose and correspondence settings
  publish: publish.yaml     # DDS domain, sizes, QoS timing
  dds: true                 # publish over DDS on a non-real-time thread
  demo:
    scene: kidney           # `tissuetrack run` without arguments: this simulated scene, recorded once
    duration_s: 20          # s, in live mode
  fem:                      # the FEM task's budget; what it relaxes and the settle rule: vision.yaml, section tracking (as `track`)
    threads: 2              # stepper threads incl. the fem_step thread (decision 0307: deep presses need the second core)
    worker_cpu: 0           # the second stepper thread on the vision core ...
    worker_priority: 85     # ... above capture (80) and vision (70): it steps in lockstep with fem_step, and the FEM idles once settled
    steps_per_tick: 32      # TLED steps per fem_step run (300 Hz) at most, settle rule every tracking.steps_per_check (2 threads: about 2.4 ms)
    max_relax_ticks: 8      # ticks; a frame is labelled at the latest this long after its targets (256 steps: the deepest frames of a red press need up to 96-160, decision 0204)
  health:
    camera_lost_s: 0.5      # s without a frame: camera lost, SAFE (label UNKNOWN)
    camera_lost_stop_s: 0   # s without a frame before the node stops with a failure (0: never)
    degraded_window_s: 1.0  # s; a deadline miss, lost pose or unsettled FEM this recent: DEGRADED
    frame_deadline_s: 0.0333333  # s, capture to hand-off for publishing (one frame at 30 Hz)
  output:
    overlay_every_n_frames: 25   # overlay PNG every N processed frames (0: none); not a divisor of the 90-frame loop, so a looped demo shows every phase of its presses
    plot: true              # plot.png: force, level and latency over time
    timeline: true          # timeline.csv: one line per published frame
  labelling:
    hysteresis_frames: 0    # frames a lower level must persist before it is shown (0: off)
    immediate_escalation: true
