# @package _global_
# Thesis sec. 5.2, Fig. 10: (4.19), square-wave cart reference between -0.5 and +0.5 m.
defaults:
  - override /controller: io_lyapunov
scenario:
  name: fig10_square_reference
  figure: 10
  source: cart_pendulum_thesis sec. 5.2
  title: "IO linearization + Lyapunov (4.19): square-wave reference +/-0.5 m"
  claim: >-
    The cart tracks the square wave; the pendulum deflects at each change, and the
    deflection at the change to -0.5 m is larger than the first, since the cart
    travels farther (1 m instead of 0.5 m).
  choices:
    square_wave: >-
      Period not stated. Chosen: 20 s (10 s per level), starting at +0.5 m at t = 0,
      long enough for the cart (slowest closed-loop pole about -1.4 1/s) to settle
      at each level.
    horizon: "Not stated; 40 s (two periods)."
signals:
  reference: {kind: square, amplitude: 0.5, period: 20.0, t0: 0.0}
sim:
  t_end: 40.0
