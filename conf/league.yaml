# The controller league (pipeline/analysis/league.py, pendulum-repro league, docs/league.md): every row's
# columns measured the same way. A row is a label and the overrides its runs get; a user adds one with
#   pendulum-repro league --config-dir mine --row "mine=controller=pole_placement"
league:
  rows:
    LQR (4.1 printed): [controller=lqr]
    LQR + Kalman: [controller=lqg]
    (4.7): [controller=io_linearization]
    (4.19): [controller=io_lyapunov]
    sliding mode: [controller=sliding_mode]
  # region of attraction (conf/roa.yaml's rule: upright and the cart settled at t_end), on a coarser
  # grid than `pendulum-repro roa`'s 101 x 101, and its line search at 2 deg
  roa: ["roa.grid.theta.n=15", "roa.grid.theta_dot.n=15", "roa.line.step=${deg:2}", "roa.progress=false"]
  # the same region with the force clipped at this many N (actuator.force_limit); null: no such column.
  # The report sets it to Appendix A's motor's stall force at the assumed supply (report.beyond.FORCE_BOUND_N)
  force_limit: null
  # Monte Carlo success (conf/robustness.yaml's rule and scenario, Fig. 9) at each parameter error
  monte_carlo:
    fractions: [0.1, 0.2, 0.3]
    n: 50
    overrides: ["robustness.progress=false"]
    bootstrap: {resamples: 2000, confidence: 0.95, seed: 0}
  effort_scenario: fig09_step_reference       # RMS and peak force, the cart's settling time (Fig. 9)
  # Fig. 9 again through the DC motor and its LQR (Appendix C): the peak |Va| with the supply unlimited,
  # and the outcome at the assumed supply (conf/report/supply.yaml: assumed_supply_v; the thesis states none)
  motor_overrides: [actuator=dc_motor_lqr]
  # RMS theta and x under the thesis's noise: Fig. 13's noise on the measured x and theta, held at the
  # origin (no square wave, no initial angle), so that the numbers are the noise's alone
  noise_scenario: fig13_noise_x_theta_square
  noise_overrides: ["signals.reference.kind=none", "plant.initial_state.theta=0.0"]
  # sliding mode's chattering against its boundary layer: the thesis's Fig. 12 (noise on the
  # measured cart position), the command sampled every dt_out
  chattering:
    scenario: fig12_noise_x_square
    dt_out: 0.001                       # s: the grid the total variation is summed on
    boundary_layers: [0.005, 0.01, 0.03, 0.1, 0.3, 1.0]
