# @package _global_
# Thesis sec. 3.3.1, Fig. 4: natural dynamics after a small quick push on the cart.
defaults:
  - override /controller: none
scenario:
  name: fig04_impulse
  figure: 4
  source: cart_pendulum_thesis sec. 3.3.1
  title: "Open loop: response to an impulse on the cart"
  claim: >-
    The cart moves back and forth a little and comes practically to rest near the
    origin; the pendulum falls and oscillates about the hanging position until it
    settles at 180 deg.
  choices:
    impulse: >-
      The thesis gives neither the size nor the width of the impulse. Chosen: 0.1 N s
      as a 10 N pulse for 10 ms at t = 0. With Beq > 0 the cart then comes to rest at
      impulse / Beq = 1.85 cm from the origin, whatever the pendulum does.
    horizon: "Not stated; 30 s lets the pendulum settle at 180 deg."
signals:
  input: {kind: impulse, area: 0.1, width: 0.01, t0: 0.0}
sim:
  t_end: 30.0
  stop_on_fall: false
