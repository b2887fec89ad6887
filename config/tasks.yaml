# Task table of the edge node: base tick, rate groups (one worker thread each) and tasks.
# Read by tt::config::load_task_table (base/config/task_table_file.hpp) into tt::rt::TaskTable
# (rt/README.md describes the model); unknown keys are errors.
#
# base_tick:          exactly one of
#   rate_hz           base tick rate in Hz (period rounded to the nearest ns: 300 Hz -> 3333333 ns)
#   period_ns         base tick period in ns (integer, >= 10000)
#
# groups:             list; one worker thread per group, running its due tasks in table order
#   name              unique group name
#   priority          SCHED_FIFO priority 1..99 (default 50; applied if the OS allows it, else warned)
#   cpu               CPU number the thread is pinned to, -1 = any CPU (default -1)
#
# tasks:              list; table order is the execution order inside a group
#   name              unique task name; code is bound to it at wiring time (Scheduler::bind)
#   group             name of its rate group
#   divisor | rate_hz the task runs every `divisor` base ticks (default 1), or give its rate in Hz,
#                     which must be base rate / whole number (else a configuration error)
#   offset            base tick within its period on which it runs, 0 <= offset < divisor (default 0)
#   budget_ns         execution time allowed per run in ns (required); longer counts an overrun
#   deadline_ns       must finish this long after its tick's release, in ns (default 0 = its period)
#
# Checked at start: rates divide the base tick, offset < divisor, budget <= deadline <= period, and
# per group the budgets fit: summed budgets normalised to the group's fastest period must not exceed
# that period, and the tasks due on one tick must fit before the group's next release.
#
# This table: base tick 300 Hz (3.333 ms). The camera delivers 30 Hz. Capture polls the camera every
# tick (a frame waits at most one tick); pose and correspondence run once per frame period, on the tick
# on which the node expects the frame, after capture. The FEM stepper runs every tick (a fixed budget
# of explicit TLED steps, relaxing toward the newest targets). Labelling checks every tick and labels
# a frame as soon as the FEM has settled on its targets (deploy/edge-node/README.md,
# docs/decisions/0600-edge-node-frame-flow.md).

base_tick:
  rate_hz: 300

groups:
  - name: fem          # time-critical physics: highest priority, own core
    priority: 90
    cpu: 1
  - name: capture      # frame grab into the frame pool
    priority: 80
    cpu: 0
  - name: vision       # pose and correspondences for the frame just captured
    priority: 70
    cpu: 0
  - name: labelling    # force estimate and risk level from the newest mesh state
    priority: 60
    cpu: 1
  - name: health       # statistics and status, low priority, any core
    priority: 10
    cpu: -1

tasks:
  - name: fem_step
    group: fem
    rate_hz: 300
    budget_ns: 3000000      # 3 ms of the 3.333 ms tick: 32 quasi-static steps of the 6k kidney on 2 threads take 2.3-2.4 ms (p50), 3.2 ms (p90) in the node
    deadline_ns: 3333333

  - name: capture
    group: capture
    rate_hz: 300            # polls the camera every tick; returns at once when nothing is new
    budget_ns: 1500000      # 1.5 ms: copy a 640x480 RGB-D frame into a pool frame, hand over its index
    deadline_ns: 3333333

  - name: pose
    group: vision
    rate_hz: 30
    offset: 0               # the capture tick: capture (higher priority, same CPU) has copied the frame first (decision 0307)
    budget_ns: 8000000      # 8 ms: ArUco board detection and pose
    deadline_ns: 12000000
  - name: correspondence
    group: vision
    rate_hz: 30
    offset: 0               # right after pose, same activation
    budget_ns: 10000000     # 10 ms: visible keypoints, the two OBB tests in the search index (grid by default)
    deadline_ns: 25000000

  - name: labelling
    group: labelling
    rate_hz: 300            # every tick: labels a frame once the FEM has settled on its targets
    budget_ns: 1000000      # 1 ms: force from the mesh state, GMM risk level, hand-off to DDS
    deadline_ns: 3333333

  - name: health
    group: health
    rate_hz: 1
    offset: 5
    budget_ns: 5000000      # 5 ms: snapshot statistics, publish status
    deadline_ns: 100000000
