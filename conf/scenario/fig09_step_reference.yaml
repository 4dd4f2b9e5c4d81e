# @package _global_
# Thesis sec. 5.2, Fig. 9: (4.19) on the nonlinear plant, cart reference 0.5 m.
defaults:
  - override /controller: io_lyapunov
scenario:
  name: fig09_step_reference
  figure: 9
  source: cart_pendulum_thesis sec. 5.2
  title: "IO linearization + Lyapunov (4.19): reference x = 0.5 m from rest"
  claim: >-
    The cart moves to the 0.5 m reference; the pendulum deflects to compensate the
    cart's motion, and both settle.
  choices:
    reference: "A step to 0.5 m at t = 0 (the text: 'a reference position x = 0.5 m')."
    horizon: "Not stated; 20 s."
signals:
  reference: {kind: step, amplitude: 0.5, t0: 0.0}
sim:
  t_end: 20.0
