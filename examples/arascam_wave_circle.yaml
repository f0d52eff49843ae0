# Seed 004 (ARAS-CAM): wave-based control on elastic cables, a 0.4 m circle at 2 m height,
# with the controller's anchors 3 % off (kinematic uncertainty) and noisy force sensors.
schema_version: 1
name: arascam-wave-circle
robot: arascam
duration: 10.0
control_rate: 500.0
plant: {model: elastic, integrator: rk4, substeps: auto}
controller: {type: wave}
trajectory: {type: circle, radius: 0.4, period: 10.0, center: [0.35, 0.15, 2.0]}
sensors: {noise: {tensions: 0.5}, quantize_encoders: true}
model_errors: {anchor_scale: 1.03}
seed: 4  # noise and model-error seed (sensors.seed, model_errors.seed)
