schema_version: 1
name: p2us3-fl-variation
robot: p2us3
duration: 2.0
control_rate: 1000.0
# the plant's parameters change during the run, unknown to the controller: a 0.6 kg payload
# and 1.5 x rail friction from 1 s on, the payload taken off again at 1.5 s (friction stays)
plant:
  model: rigid
  integrator: rk4
  substeps: 1
  variation:
    - {at: 1.0, payload: 0.6, friction_scale: 1.5}
    - {at: 1.5, payload: 0.0}
# and the controller's model underestimates the rail friction by 20 %
model_errors: {friction_scale: 0.8}
controller: {type: feedback_linearization, kp: 900, kd: 60}
trajectory: {type: spiral, amplitude: 0.04, period: 2.0, z_rate: 0.02, center: [0.0, 0.0, 0.2], duration: 2.0}
