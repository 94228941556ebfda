
# armbench scenario: preset paper-mimo2-reversed, fully resolved
# Section IV-B: 2-D MIMO example (afs1) with b = -1 (reversed actuators), PLOE jumping at t = 3 s, 20 s
# Run it: armbench run --scenario THIS.yaml --out DIR
preset: paper-mimo2-reversed
scene:
  paper_mimo2: {}
  q0: [0.2, 0.1]
  dq0: [0, 0]
  clear_payloads: true
controller:
  computed_torque: {kp: 400, kd: 40}
faults:
  polarity: POLARITY_NEGATIVE
  actuators:
    - segments:
        - {t_start: 0, t_end: 3, rho: 0.9+0.1*sin(t), epsilon: 0.02*tanh(2*t)}
        - {t_start: 3, rho: 0.8+0.2*sin(t), epsilon: 0.02*tanh(2*t)}
    - segments:
        - {t_start: 0, t_end: 3, rho: 1-0.2*tanh(t), epsilon: 0.02*cos(3*t)}
        - {t_start: 3, rho: 0.2, epsilon: 0.02*cos(3*t)}
  disturbances: [0.05*q1*dq1*sin(t), 0.05*q2*dq2*sin(t)]
  clear_saturation_limits: true
  clear_actuator_faults: true
  clear_sensor_faults: true
reference:
  sinusoids:
    - {offset: 0.2, amplitude: 0.2, omega: 1, phase: 1.5707963267948966}
    - {offset: 0.25, amplitude: 0.25, omega: 1}
options:
  dt: 1e-05
  control_period: 0
  duration: 20
  decimation: 100
  chunk_samples: 1000
  max_joint_velocity: 1000
  settle_band: 0.01
  controllability:
    alpha: ALPHA_KIND_MATRIX
    alpha_entries: [1+0.1*sin(t), 0.1*sin(q1), 0.1*sin(q1), 0.4+0.1*cos(t)]
  confirm_divergence: false
params: {t_fault: 3}
bindings: {faults.actuators.0.segments.0.t_end: t_fault, faults.actuators.1.segments.1.t_start: t_fault, faults.actuators.1.segments.0.t_end: t_fault, faults.actuators.0.segments.1.t_start: t_fault}
