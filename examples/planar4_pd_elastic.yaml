# planar4 on elastic cables, Cartesian PD + tension distribution, step disturbance.
schema_version: 1
name: planar4-pd-elastic
robot: planar4
duration: 1.0
control_rate: 1000.0
plant: {model: elastic, integrator: rk4, substeps: auto}
controller: {type: cartesian_pd, kp: 400.0, kd: 40.0}
disturbance: {wrench: [0.05, 0.0], start: 0.3, stop: 0.6}
sensors: {noise: {pose: 1.0e-5, pose_rate: 1.0e-4}}
seed: 3  # noise and model-error seed (sensors.seed, model_errors.seed)
