# @package _global_
# Rocha (2019) eq. (7): the open-loop PWM step v_l = v_r = Gu (mu Vb - Vo) u(t - t_a),
# on the nonlinear model (27)-(28), from rest at the upright, until the robot falls.
defaults:
  - override /plant: two_wheel
  - override /actuator: pwm_driver
  - override /controller: none
scenario:
  name: tw_pwm_step_open_loop
  figure: null
  source: two_wheel_pendulum_equations eq. (7), (27)-(28)
  title: "Two-wheel, open loop: PWM step (7) on the nonlinear model"
  claim: >-
    Nothing balances the robot: once the step is applied the motors drive the wheels
    forward, the reaction tips the body backwards (psi < 0) and it falls. Before t_a the
    robot rests exactly at the upright equilibrium. The linear model (33)
    (tw_pwm_step_open_loop_linear) follows the same fall at first and parts from it as
    |psi| grows.
  choices:
    duty: "The document gives no value of Gu; 0.1 (10 % duty, 0.81 V) -- small, so the fall is the instability's, not the drive's."
    step_time: "t_a not given; 0.5 s, so the trajectory shows the robot at rest first."
    supply: "mu Vb - Vo with the NXTway-GS firmware constants mu = 0.001089, Vo = 0.625 V and Vb = 8000 mV (8.087 V)."
    fall: "Fallen when |psi| > 90 deg (body horizontal); sim.fall_angle_deg."
    horizon: "3 s; the run stops at the fall."
signals:
  pwm: {Gu: 0.1, t_a: 0.5}   # (7); signals.input below is computed from these
  input:
    kind: step
    t0: ${signals.pwm.t_a}
    amplitude: ${pwm_volts:${signals.pwm.Gu},${actuator.mu},${actuator.Vb},${actuator.Vo}}
sim:
  t_end: 3.0
  dt_out: 0.001
