# Seed 002 (head-neck rehabilitation robot): joint-space control of the four MX-64 servos on the
# motor angles from inverse kinematics (with the idler pulleys), an infinity shape along x, on
# elastic cables (with rigid cables the internal forces of a position-controlled, redundant
# robot are undetermined).
schema_version: 1
name: rehab1r2t-joint-pid-infinity
robot: rehab1r2t
duration: 8.0
control_rate: 500.0
plant: {model: elastic, integrator: rk4, substeps: auto}
controller: {type: joint_pid, output: servo}
trajectory: {type: infinity, axis: x, width: 0.2, height: 0.1, period: 8.0}
sensors: {quantize_encoders: true}
seed: 2  # noise and model-error seed (sensors.seed, model_errors.seed)
