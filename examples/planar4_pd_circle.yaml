# planar4 (seed 000), rigid cables as tension sources, Cartesian PD + ICF, circle.
schema_version: 1
name: planar4-pd-circle
robot: planar4
duration: 2.0
control_rate: 1000.0
plant: {model: rigid, integrator: rk4, substeps: 1}
controller: {type: cartesian_pd, kp: 900.0, kd: 60.0}
trajectory: {type: circle, radius: 0.05, period: 2.0}
sensors: {noise: {pose: 0.0}, delay_steps: 0}
seed: 1  # noise and model-error seed (sensors.seed, model_errors.seed)
