# Mesh -> MJCF conversion (scenes.convert); the generator uses the same settings.
up: auto            # auto: glb/gltf are y-up (glTF spec), obj/ply z-up; or force y / z
cache_dir: null     # CoACD cache; null -> $MUJOCO_VLN_CACHE/coacd or ~/.cache/mujoco-vln/coacd
collision:
  hull_ratio: 0.95      # a piece whose volume is >= this share of its hull gets the plain hull
  min_piece: 0.03       # pieces smaller than this (m) get no collision (knobs, handles)
  flat_height: 0.02     # pieces lying on the floor lower than this (rugs) get no collision
  flat_thickness: 0.02  # open flat surfaces are thickened to this to make a solid hull
  skirts: true          # fill under every part inside nav.height_band down to the band's bottom (a
                        # hidden prism of its footprint), as the nav grid counts it: the robot meets a
                        # table top or shelf as a wall instead of driving under it until its mast
                        # catches the edge and tips it over (false: the scenes before 2026-12-22)
  coacd:
    threshold: 0.08
    max_convex_hull: 16
    preprocess_mode: auto
    resolution: 1000
    mcts_nodes: 10
    mcts_iterations: 60
    mcts_max_depth: 2
    decimate: true
    max_ch_vertex: 32
    seed: 0
physics:
  timestep: 0.002
  integrator: implicitfast
  friction: [1.0, 0.005, 0.0001]
visual:
  fovy: 90
  offwidth: 640
  offheight: 480
  offsamples: 0      # multisampling is expensive in software rendering
  shadows: false
  near: 0.02         # metres
  far: 40.0          # metres
  ambient: 0.35
  headlight: 0.45
  sun: 0.25
  lights:
    - [0.3, 0.2, -1.0]
    - [-0.4, -0.3, -1.0]
nav:
  robot_radius: 0.1
  resolution: 0.05
  height_band: [0.03, 1.5]
  semantic_resolutions: [0.05, 0.12]
