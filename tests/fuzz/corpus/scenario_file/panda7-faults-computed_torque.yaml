
# armbench scenario: preset panda7-faults, fully resolved
# Franka Panda (URDF, Gaz et al. 2019 dynamics) under PLOE + bias faults jumping at t = 5 s, joint sinusoids about the ready pose, 10 s
# Run it: armbench run --scenario THIS.yaml --out DIR
preset: panda7-faults
scene:
  arm:
    base_position: {}
    base_orientation: {w: 1}
    gravity: {z: -9.81}
    model: panda
    saturate_at_effort_limits: false
  q0: [0, -0.78539816339744828, 0, -2.3561944901923448, 0, 1.5707963267948966, 0.78539816339744828]
  dq0: [0, 0, 0, 0, 0, 0, 0]
  clear_payloads: true
controller:
  computed_torque: {kp: 400, kd: 40}
faults:
  polarity: POLARITY_POSITIVE
  actuators:
    - segments:
        - {t_start: 0, t_end: 5, rho: 0.9+0.1*sin(t), epsilon: 0.2*tanh(2*t)}
        - {t_start: 5, rho: 0.45+0.1*cos(t), epsilon: 0.2*tanh(2*t)}
    - segments:
        - {t_start: 0, t_end: 5, rho: 1-0.2*tanh(t), epsilon: 0.2*cos(t)}
        - {t_start: 5, rho: 0.4-0.1*sin(t), epsilon: 0.2*cos(t)}
    - segments:
        - {t_start: 0, t_end: 5, rho: 0.9+0.1*sin(t), epsilon: 0.2*tanh(2*t)}
        - {t_start: 5, rho: 0.35+0.1*cos(t), epsilon: 0.2*tanh(2*t)}
    - segments:
        - {t_start: 0, t_end: 5, rho: 1-0.2*tanh(t), epsilon: 0.2*cos(t)}
        - {t_start: 5, rho: 0.45-0.1*sin(t), epsilon: 0.2*cos(t)}
    - segments:
        - {t_start: 0, t_end: 5, rho: 0.9+0.1*sin(t), epsilon: 0.2*tanh(2*t)}
        - {t_start: 5, rho: 0.4+0.1*cos(t), epsilon: 0.2*tanh(2*t)}
    - segments:
        - {t_start: 0, t_end: 5, rho: 1-0.2*tanh(t), epsilon: 0.2*cos(t)}
        - {t_start: 5, rho: 0.35-0.1*sin(t), epsilon: 0.2*cos(t)}
    - segments:
        - {t_start: 0, t_end: 5, rho: 0.9+0.1*sin(t), epsilon: 0.2*tanh(2*t)}
        - {t_start: 5, rho: 0.45+0.1*cos(t), epsilon: 0.2*tanh(2*t)}
  disturbances: [0.05*dq1*sin(t), 0.05*dq2*cos(t), 0.05*dq3*sin(t), 0.05*dq4*cos(t), 0.05*dq5*sin(t), 0.05*dq6*cos(t), 0.05*dq7*sin(t)]
  clear_saturation_limits: true
  clear_actuator_faults: true
  clear_sensor_faults: true
reference:
  sinusoids:
    - {amplitude: 0.3, omega: 1}
    - {offset: -0.78539816339744828, amplitude: 0.3, omega: 1, phase: 0.78539816339744828}
    - {amplitude: 0.3, omega: 1, phase: 1.5707963267948966}
    - {offset: -2.3561944901923448, amplitude: 0.3, omega: 1, phase: 2.3561944901923448}
    - {amplitude: 0.3, omega: 1, phase: 3.1415926535897931}
    - {offset: 1.5707963267948966, amplitude: 0.3, omega: 1, phase: 3.9269908169872414}
    - {offset: 0.78539816339744828, amplitude: 0.3, omega: 1, phase: 4.71238898038469}
options:
  dt: 2e-05
  control_period: 0
  duration: 10
  decimation: 50
  chunk_samples: 1000
  max_joint_velocity: 1000
  settle_band: 0.01
  controllability: {alpha: ALPHA_KIND_OFF}
  confirm_divergence: false
