# Differential-drive robot and the closed-loop controller that executes VLN-CE's discrete actions
# (suite.robot). Geometry (wheel radius, track) is read from suite/assets/robot.xml; the values
# here that describe geometry (radius, camera_height, fovy) are checked against / applied to it.
xml: null                 # null -> suite/assets/robot.xml
radius: 0.1               # collision radius of the base (m); checked against the chassis geom
camera_height: 1.25       # height of the 'eye' camera above the floor (m)
fovy: 90                  # vertical field of view (deg); square images -> HFOV 90
floor_z: 0.0              # floor top of generated scenes (m); reset() places the wheels on it

# actions
forward_m: 0.25
turn_deg: 15.0

physics:
  timestep: 0.004         # s; overrides the scene's 2 ms (robot contacts are stable at 4 ms with implicitfast)
  substeps: 2             # physics steps per control update (python overhead vs. control bandwidth)
  wheel_kv: 0.5           # velocity-servo gain of each wheel (N m s / rad)
  wheel_force: 0.3        # |torque| limit of each wheel actuator (N m): traction-limited, cannot flip the base
  contact_solref: [0.008, 1.0]   # chassis / mast: stiff contacts -> shallow penetration into walls
  support_solref: [0.01, 1.0]    # wheels / casters on the floor: stiff enough not to ring, soft enough not to chatter
  settle_steps: 25        # physics steps after reset (wheels held at zero speed)

profile:                  # feed-forward trapezoidal velocity profile of the reference pose
  v_max: 1.2              # m/s
  a_max: 3.5              # m/s^2  (tipping limit is ~9 m/s^2)
  w_max: 6.0              # rad/s
  alpha_max: 60.0         # rad/s^2

gains:                    # pose-tracking feedback (robot frame), added to the feed-forward
  k_x: 20.0               # 1/s   longitudinal
  k_y: 200.0              # 1/m^2 lateral (through heading, scaled by the reference speed)
  k_yaw: 25.0             # 1/s   heading hold
  kd_v: 1.0               # -     damping on base speed error (contact compliance ringing)
  kd_yaw: 1.0             # -     damping on yaw-rate error
  v_limit: 1.5            # m/s   clip of the commanded base speed
  w_limit: 8.0            # rad/s clip of the commanded yaw rate

done:                     # an action ends when all hold after the profile has finished ...
  pos_tol: 0.002          # m
  yaw_tol_deg: 0.1
  v_tol: 0.02             # m/s
  w_tol: 0.1              # rad/s
  max_steps: 200          # ... or at this many physics steps (cap)

blocked:                  # commanded vs. achieved motion
  lag_m: 0.03             # reference ahead of the base by more than this -> blocked
  lag_yaw_deg: 5.0
  brake_steps: 20         # physics steps with zero wheel speed after a blocked move

slide:                    # env.allow_sliding=true (the R2R-CE rule): a blocked FORWARD continues along the obstacle
  min_m: 0.01             # slides shorter than this are not made (head-on, corners)
  clearance_m: 0.01       # the slide ends this far off the obstacle it met, so the end pose touches nothing

failure:
  tilt_deg: 25.0          # roll/pitch beyond this -> tipped
  sink_m: 0.02            # base origin below floor_z - sink_m -> sank
  rise_m: 0.05            # base origin above floor_z + rise_m -> launched
  speed: 5.0              # |linear velocity| (m/s) or |angular| (10x, rad/s) beyond this -> unstable
  penetration_m: 0.03     # a contact deeper than this -> stuck inside geometry
