# DDS publishing of the edge node and the matching settings of the console (section `publish:`).
# Every value has a unit and a default; unknown keys are errors. Described in docs/dds-topics.md.
publish:
  domain_id: 0                      # DDS domain (0..230); `tissuetrack console --domain N` overrides
  cyclonedds_config: cyclonedds.xml # Cyclone XML, relative to this file; CYCLONEDDS_URI wins if set
                                    # (comma-separated files are merged: cyclonedds.xml,dds-security/security.xml turns DDS Security on)
  node_name: tissuetrack-node       # at most 31 characters, shown by the console
  max_vertices: 20000               # preallocated surface size (IDL ceiling 65536)
  max_triangles: 40000              # preallocated triangles of the surface model (ceiling 131072)
  max_tasks: 16                     # task statistics in NodeHealth (ceiling 16)
  queue_depth: 4                    # preallocated samples per topic between RT tasks and the publisher
  frame_period_s: 0.0333333         # nominal frame period of the node
  deadline_s: 0.1                   # DEADLINE on ForceLevel and DeformedSurface (3 frame periods)
  liveliness_lease_s: 0.2           # MANUAL_BY_TOPIC lease of ForceLevel (longer than deadline_s)
  fem_fresh_s: 0.1                  # ForceLevel is written only if a good FEM step is this recent
  max_blocking_s: 0.02              # longest a RELIABLE write may block the publisher thread
  camera_image:
    enabled: true                   # JPEG colour frames for the console's view (encoded on a thread of their own at nice 10, never an RT thread)
    every_n_frames: 3               # reduced rate: one frame in N (3: 10 Hz of a 30 Hz camera)
    max_width: 1280                 # px, preallocated
    max_height: 720                 # px, preallocated
    jpeg_quality: 80                # 1..100
    downscale: 2                    # sent at 1/N width and height (1..8): N = 2 encodes a quarter of the pixels
