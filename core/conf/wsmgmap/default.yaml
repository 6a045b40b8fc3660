# WS-MGMap options, shared by `suite.train agent=wsmgmap` and `suite.run agent=wsmgmap`.
# The first five are the paper's ablations; a run's variant name (results store, checkpoint
# file) lists the ones changed, e.g. `wsmgmap.map=fine wsmgmap.dagger=false` -> variant
# "map=fine,dagger=false", checkpoint agents/checkpoints/wsmgmap_map-fine_dagger-false_r2r_mini.pt.
map: multi               # none | fine | semantic | multi (fine-grained + hallucinated semantic)
aux: soft                # none | hard | soft  (localisation ground truth of l_o; map=none has no l_o)
feature_layer: last      # first | last | classification  (U-Net layer projected into the fine map)
hallucination: true      # false: the semantic branch reads the observed (projected) U-Net argmax
dagger: true             # false: teacher forcing only
perception: unet         # unet | gt_segmentation: a diagnostic, never ranked (privileged): the fine map holds
                         # the simulator's one-hot classes instead of U-Net features (how much is perception?)
record_all: false        # training data also records the other layers' maps and the observed semantic map,
                         # so feature_layer / hallucination variants can copy it (suite.train cache.tf_from=RUN_DIR)
loss:                    # L = semantic * l_s + alpha l_o + beta l_p + gamma l_w
  semantic: 1.0          # the paper's l_s weight (the released code uses 0.1)
  alpha: 10.0
  beta: 10.0
  gamma: 10.0
  tau: 1.0               # soft GT temperature: paper 1 (softmax of P'), released code 0.07
  hard_threshold: 1.0    # aux=hard: cells within this many metres of the path share the mass
control:
  lookaround: 24         # initial left turns (24 x 15 deg = 360 deg), released code
  decision_every: 3      # a new waypoint every 3 steps (paper)
  map_every: 3           # U-Net + projection every 3 steps (CPU cost; 1 = every frame)
  stop_progress: 0.8     # STOP when predicted progress exceeds this (paper)
  waypoint_radius: 3.0   # ground-truth waypoint circle, metres (paper; released code 2.44)
  expert_stop: 0.5       # collection: the expert stops this close (geodesic m) to the goal
  pixel_stride: 1        # project every k-th pixel (1 = all 224 x 224)
  path_area: 1.0         # evaluation: a waypoint within this many metres of the path is "in the path area"
