# @package _global_
# Thesis sec. 5.3, Fig. 12: as Fig. 10 with band-limited white noise on the measured cart position.
defaults:
  - fig10_square_reference
  - _self_
scenario:
  name: fig12_noise_x_square
  figure: 12
  source: cart_pendulum_thesis sec. 5.3
  title: "(4.19) + noise (power 1e-6) on the measured cart position, square-wave reference"
  claim: >-
    The controller tracks the reference with small oscillations about it; the
    pendulum stays upright with small oscillations about 0 and peaks of about
    +/-15 deg at the reference changes.
  choices:
    noise: >-
      Power 1e-6 is the thesis's. Sample time and seed are not stated. Chosen:
      Simulink's block defaults, Ts = 0.1 s and seed 23341 (the realization is
      numpy's, not Simulink's). The noise enters the measurement the controller
      sees, never the true state.
signals:
  noise:
    x: {power: 1.0e-6, sample_time: 0.1, seed: 23341}
