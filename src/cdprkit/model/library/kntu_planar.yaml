schema_version: 1
name: kntu_planar
motion: planar_rigid
metadata:
  source: "KNTU planar cable robot (K. N. Toosi University of Technology), parameters as published with CASPR (darwinlau/CASPR, data/model_config/models/SCDM/planar_manipulators/KNTU_planar)"
  description: "Planar 1R2T robot (x, y, phi) with 4 cables from the corners of a 2.24 x 2.10 m frame to the two ends of a 0.30 m bar-like platform (two cables per end)."
  assumptions:
    - "Point anchors (no pulley geometry), as in CASPR."
    - "The plane of motion is horizontal (CASPR's PLANAR_XY joint with gravity along -z): gravity is out of the plane and has no in-plane effect."
    - "Tension limits 0.001 N to 60 N as published."
    - "Workspace x, y in [-0.9, 0.9] m and phi in [-90, 90] deg: CASPR's joint limits (+-1.0 m, +-pi) contain poses where an attachment meets an anchor (zero cable length, e.g. x = -0.978, y = -1.0, phi = -19.5 deg) and, beyond +-90 deg, poses where the two cables of a pair cross the platform. The tensions can balance a zero wrench only for |phi| below about 43 deg at the centre and about 21 deg elsewhere (checked numerically)."
    - "Home pose (0, 0, 0), CASPR's q_initial."
    - "Drum radius 0.02 m, gear ratio 1, winch inertia 1e-3 kg m^2, winch damping 0.01 N m s/rad, encoder 4096 ticks/rev, cable stiffness EA = 2e4 N and no axial damping are not given by the source."
gravity: [0.0, 0.0, -9.81]
platform:
  mass: 5.0
  inertia: [[0.0, 0.0, 0.0], [0.0, 0.0, 0.0], [0.0, 0.0, 0.1]]
cable_defaults:
  drum_radius: 0.02
  winch_inertia: 0.001
  winch_damping: 0.01
  gear_ratio: 1.0
  encoder_ticks: 4096
  stiffness_EA: 2.0e4
  damping: 0.0
  t_min: 0.001
  t_max: 60.0
cables:
  - {name: c1, anchor: [-1.12, -1.05], attachment: [-0.15, 0.0]}
  - {name: c2, anchor: [-1.12, 1.05], attachment: [-0.15, 0.0]}
  - {name: c3, anchor: [1.12, -1.05], attachment: [0.15, 0.0]}
  - {name: c4, anchor: [1.12, 1.05], attachment: [0.15, 0.0]}
workspace:
  lower: [-0.9, -0.9, -1.5707963267948966]
  upper: [0.9, 0.9, 1.5707963267948966]
home_pose: [0.0, 0.0, 0.0]
