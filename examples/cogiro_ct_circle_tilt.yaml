# A 6-DOF rigid body on 8 cables with swivel pulleys (CoGiRo, LIRMM/Tecnalia): computed-torque
# control through the winches, a 0.5 m horizontal circle while the platform tilts, with 2 %
# mass error in the controller's model and encoder quantisation.
schema_version: 1
name: cogiro-ct-circle-tilt
robot: cogiro
duration: 8.0
control_rate: 1000.0
plant: {model: rigid_winch, integrator: rk4, substeps: 1}
controller: {type: computed_torque, kp: 400, kd: 40}
trajectory:
  type: circle
  radius: 0.5
  period: 8.0
  orientation: {amplitude: [0.0, 0.0, 0.05], period: 8.0}
sensors: {quantize_encoders: true}
model_errors: {mass_scale: 1.02}
seed: 3  # noise and model-error seed (sensors.seed, model_errors.seed)
