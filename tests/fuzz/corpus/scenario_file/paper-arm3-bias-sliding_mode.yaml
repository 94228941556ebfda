
# armbench scenario: preset paper-arm3-bias, fully resolved
# paper-arm3 with a 0.02 rad x severity bias on the q1 sensor from t_fault = 5 s
# Run it: armbench run --scenario THIS.yaml --out DIR
preset: paper-arm3-bias
scene:
  arm:
    links:
      - mass: 0.5
        length: 1
        com_offset: 0.5
        inertia_diag: {x: 1.5, y: 1.5, z: 1.5}
        joint_axis: {z: 1}
      - mass: 0.5
        length: 1
        com_offset: 0.5
        inertia_diag: {x: 1, y: 1, z: 1}
        joint_axis: {z: 1}
      - mass: 0.5
        length: 1
        com_offset: 0.5
        inertia_diag: {x: 0.5, y: 0.5, z: 0.5}
        joint_axis: {z: 1}
    base_position: {}
    base_orientation: {w: 1}
    gravity: {y: -9.81}
    saturate_at_effort_limits: false
  q0: [0.5, 0.1, 0.12]
  dq0: [0, 0, 0]
  clear_payloads: true
controller:
  sliding_mode: {lambda: 20, k: 200, phi: 0.1}
faults:
  polarity: POLARITY_POSITIVE
  actuators:
    - segments:
        - {t_start: 0, t_end: 5, rho: 1-0.2*tanh(t), epsilon: 0.01*tanh(2*t)}
        - {t_start: 5, rho: 0.8+0.05*sin(t), epsilon: 0.01*tanh(2*t)}
    - segments:
        - {t_start: 0, t_end: 5, rho: 0.9+0.1*sin(t), epsilon: 0.01*cos(t)}
        - {t_start: 5, rho: 0.2+0.05*cos(t), epsilon: 0.01*cos(t)}
    - segments:
        - {t_start: 0, t_end: 5, rho: 0.9+0.1*cos(t), epsilon: 0.01*sin(3*t)}
        - {t_start: 5, rho: 0.2-0.05*tanh(t), epsilon: 0.01*sin(3*t)}
  disturbances: [0.02*dq1*sin(t), 0.02*dq2*cos(t), 0.02*dq3*sin(t)]
  clear_saturation_limits: true
  clear_actuator_faults: true
  sensor_faults:
    - joint: 1
      signal: SENSED_SIGNAL_Q
      t_start: 5
      bias: {bias: 0.02}
reference:
  sinusoids:
    - {offset: 0.5, amplitude: 0.5, omega: 1}
    - {offset: 0.5, amplitude: 0.5, omega: 1, phase: -1.5707963267948966}
    - {offset: 0.5, amplitude: 0.5, omega: 1, phase: 3.1415926535897931}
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
    alpha_entries: [0.6+0.05*sin(t), 0.01*sin(q1), 0, 0.01*sin(q1), 0.2+0.05*cos(t), 0.01*sin(q2), 0, 0.01*sin(q2), 0.2-0.05*tanh(t)]
  confirm_divergence: false
params: {severity: 1, t_fault: 5}
bindings:
  faults.sensor_faults.0.bias.bias: 0.02*severity
  faults.actuators.2.segments.1.t_start: t_fault
  faults.actuators.0.segments.0.t_end: t_fault
  faults.actuators.1.segments.1.t_start: t_fault
  faults.actuators.1.segments.0.t_end: t_fault
  faults.actuators.2.segments.0.t_end: t_fault
  faults.actuators.0.segments.1.t_start: t_fault
  faults.sensor_faults.0.t_start: t_fault
