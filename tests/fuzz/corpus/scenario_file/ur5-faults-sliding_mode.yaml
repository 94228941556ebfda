
# armbench scenario: preset ur5-faults, fully resolved
# UR5 (URDF, UR's published DH and masses) under PLOE + bias faults jumping at t = 2 s, joint sinusoids about a bent pose, 4 s at dt = 2e-6
# Run it: armbench run --scenario THIS.yaml --out DIR
preset: ur5-faults
scene:
  arm:
    base_position: {}
    base_orientation: {w: 1}
    gravity: {z: -9.81}
    model: ur5
    saturate_at_effort_limits: false
  q0: [0, -1.5707963267948966, 1.5707963267948966, -1.5707963267948966, -1.5707963267948966, 0]
  dq0: [0, 0, 0, 0, 0, 0]
  clear_payloads: true
controller:
  sliding_mode: {lambda: 20, k: 200, phi: 0.1}
faults:
  polarity: POLARITY_POSITIVE
  actuators:
    - segments:
        - {t_start: 0, t_end: 2, rho: 0.9+0.1*sin(t), epsilon: 0.2*tanh(2*t)}
        - {t_start: 2, rho: 0.45+0.1*cos(t), epsilon: 0.2*tanh(2*t)}
    - segments:
        - {t_start: 0, t_end: 2, rho: 1-0.2*tanh(t), epsilon: 0.2*cos(t)}
        - {t_start: 2, rho: 0.4-0.1*sin(t), epsilon: 0.2*cos(t)}
    - segments:
        - {t_start: 0, t_end: 2, rho: 0.9+0.1*sin(t), epsilon: 0.2*tanh(2*t)}
        - {t_start: 2, rho: 0.35+0.1*cos(t), epsilon: 0.2*tanh(2*t)}
    - segments:
        - {t_start: 0, t_end: 2, rho: 1-0.2*tanh(t), epsilon: 0.2*cos(t)}
        - {t_start: 2, rho: 0.45-0.1*sin(t), epsilon: 0.2*cos(t)}
    - segments:
        - {t_start: 0, t_end: 2, rho: 0.9+0.1*sin(t), epsilon: 0.2*tanh(2*t)}
        - {t_start: 2, rho: 0.4+0.1*cos(t), epsilon: 0.2*tanh(2*t)}
    - segments:
        - {t_start: 0, t_end: 2, rho: 1-0.2*tanh(t), epsilon: 0.2*cos(t)}
        - {t_start: 2, rho: 0.35-0.1*sin(t), epsilon: 0.2*cos(t)}
  disturbances: [0.05*dq1*sin(t), 0.05*dq2*cos(t), 0.05*dq3*sin(t), 0.05*dq4*cos(t), 0.05*dq5*sin(t), 0.05*dq6*cos(t)]
  clear_saturation_limits: true
  clear_actuator_faults: true
  clear_sensor_faults: true
reference:
  sinusoids:
    - {amplitude: 0.3, omega: 1}
    - {offset: -1.5707963267948966, amplitude: 0.3, omega: 1, phase: 0.78539816339744828}
    - {offset: 1.5707963267948966, amplitude: 0.3, omega: 1, phase: 1.5707963267948966}
    - {offset: -1.5707963267948966, amplitude: 0.3, omega: 1, phase: 2.3561944901923448}
    - {offset: -1.5707963267948966, amplitude: 0.3, omega: 1, phase: 3.1415926535897931}
    - {amplitude: 0.3, omega: 1, phase: 3.9269908169872414}
options:
  dt: 2e-06
  control_period: 0
  duration: 4
  decimation: 500
  chunk_samples: 1000
  max_joint_velocity: 1000
  settle_band: 0.01
  controllability: {alpha: ALPHA_KIND_OFF}
  confirm_divergence: false
