# @package _global_
# The PWM step (7) of tw_pwm_step_open_loop on the linearization (33)-(35) at the upright.
defaults:
  - tw_pwm_step_open_loop
  - _self_
scenario:
  name: tw_pwm_step_open_loop_linear
  title: "Two-wheel, open loop: PWM step (7) on the linear model (33)"
  source: two_wheel_pendulum_equations eq. (7), (33)-(35)
  claim: >-
    The linear model diverges like the nonlinear one at first (unstable pole about
    7.4 1/s) and parts from it as |psi| grows; it reaches the fall angle at a different time.
  choices:
    model: "plant.model=linear: the analytic Jacobian (33) at the upright, from the same parameters."
plant:
  model: linear
