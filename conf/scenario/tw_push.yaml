# @package _global_
# Two-wheel, servo LQR (continuous): rejecting a push on the body from rest at the upright.
defaults:
  - tw_balance_tilt5
  - _self_
scenario:
  name: tw_push
  title: "Two-wheel, servo LQR: a 0.3 N s push on the body, voltage limited to 8.09 V"
  claim: >-
    The controller catches the push: it drives the wheels after the body (the voltage
    saturates at mu Vb - Vo for a moment), the body returns upright and the wheels come
    back to theta = 0.
  choices:
    push: >-
      A short horizontal push of 0.3 N s on the body's centre of mass at t = 0, from rest at
      the upright. A push that short is a jump of the velocities, M(0) [dtheta_dot,
      dpsi_dot] = [R, L] * 0.3 N s (TwoWheel.push_velocity), so the run starts with
      theta_dot = 8.3705 rad/s, psi_dot = 1.7525 rad/s. Not signals.input: a voltage pulse
      is the motors' own torque, which reacts on the body, not an external push.
    size: "0.3 N s saturates the driver but is caught; 0.4 N s makes the limited loop fall (it is caught without the limit)."
    horizon: "15 s: theta needs about 10 s to come back within 0.005 rad."
plant:
  initial_state: {psi: 0.0, theta_dot: 8.37050835825286, psi_dot: 1.7525368890631874}
sim:
  t_end: 15.0
