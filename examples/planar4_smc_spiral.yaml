# Seed 000 (Inel & Zennir): planar4 with its winch dynamics, sliding mode control with the
# paper's gains (C1 = 55000, C2 = 150, K = 150, Q = 100), spiral A = 10 cm, omega = 8 rad/s.
schema_version: 1
name: planar4-smc-spiral
robot: planar4
duration: 2.0
control_rate: 1000.0
plant: {model: rigid_winch, integrator: rk4, substeps: 1}
controller: {type: smc, c1: 55000.0, c2: 150.0, k: 150.0, q: 100.0}
trajectory: {type: spiral, amplitude: 0.1, omega: 8.0, duration: 2.0}
sensors: {quantize_encoders: true}
seed: 1  # noise and model-error seed (sensors.seed, model_errors.seed)
