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
    MPC: [controller=mpc, controller.tol=1.0e-6]   # OSQP to 1e-6, not 1e-10: a quarter of the CPU, F to 4e-4
    swing-up + catch: [controller=swing_up_catch]
  # the parts of a row that do not apply to it, and why (roa, roa_bounded, mc, runs, supply): empty columns
  # and the reason in the scorecard's not_applicable; an override league.not_applicable.MPC={} measures them
  not_applicable:
    MPC:
      roa: "a QP per sample does not broadcast over the region's batch: 225 single scipy runs of 20 s"
      roa_bounded: "as its roa (its input bound is its own u_max, the QP's constraint)"
      mc: "the Monte Carlo study runs a batch, which a QP per sample cannot broadcast over (robustness refuses it)"
      supply: "not in the league for its cost: each run of the stiff motor loop goes on scipy (python -m pipeline.supply_voltage controller=mpc bisects it, docs/league.md)"
      delay: "not in the league for its cost: a bisection of single scipy runs, a QP every 20 ms"
    swing-up + catch:
      roa: "the region's rule ends a run at the 90 deg fall angle, which a swing-up passes by design"
      roa_bounded: "as its roa"
  # the rows whose own task starts hanging at rest (a swing-up): also measured on it (from_hanging)
  from_hanging:
    rows: [swing-up + catch]
    scenario: fig05_release_5deg
    overrides: ["plant.initial_state.theta=${deg:180}", "sim.t_end=20"]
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
  # and the least supply that holds it, bisected (pipeline/analysis/supply_voltage.py's bracket) to this many V
  supply: {tol: 0.25}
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
  # delay margin by simulation: the largest delay.seconds (conf/delay: the output held on delay.hold) with
  # which this scenario's run is recovered by conf/roa.yaml's rule (no event, upright and the cart settled at
  # its t_end, 20 s), bisected to `resolution` within `bracket` (assuming one threshold)
  delay:
    scenario: fig11_release_10deg
    overrides: []
    bracket: [0.0, 0.4]    # s
    resolution: 0.002      # s
