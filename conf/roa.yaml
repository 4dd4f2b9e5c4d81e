# python -m pipeline.roa [overrides]: region of attraction of the configured closed loop.
# python -m pipeline.roa -m        : every controller below (launcher: conf/hydra/launcher/roa_joblib.yaml).
defaults:
  - config                          # plant, actuator, controller, sim as for pipeline.cli.run
  - roa/grid: cart_theta            # the grid of starts (conf/roa/grid/)
  - override controller: io_lyapunov   # a single run's default; the multirun sweeps controllers
  - override hydra/launcher: roa_joblib   # conf/hydra/launcher/roa_joblib.yaml (n_jobs)
  - _self_

roa:
  # fine 1-D search for the largest recoverable |angle| with every other state 0:
  # starts at 0, step/2, ..., max on both sides
  line: {max: "${deg:90}", step: "${deg:0.1}"}
  # 'recovered': no event over sim.t_end AND it ends near upright AND the cart has settled
  upright_deg: 2.0                  # |angle(t_end)| <= this
  upright_rate: 0.2                 # |angle rate(t_end)| <= this (rad/s)
  cart_settle_m: 0.1                # |x(t_end) - x_ref(t_end)| <= this (m); null: pendulum only.
                                    # Plants without a cart (two-wheel: plant.cart_state None) skip it
  cart_settle_rate: 0.1             # |x_dot(t_end)| <= this (m/s)
  engine: auto                      # auto (batch if the loop broadcasts, else single) | batch | single (one at a
                                    # time, sim.engine: compiled by default) | scipy (one at a time, the scipy reference)
  dt: ${sim.batch_dt_max}           # batch RK4 step, s (null: the largest <= sim.batch_dt_max that fits the signals)
  n_jobs: 2                         # threads/processes for the batch, processes for one-at-a-time runs
  # one grid over N jobs: -m roa.shards=N 'roa.shard=range(N)' (each job a contiguous slice of
  # the grid and line starts, in <case>/shard-<k>-of-<N>/); the multirun summary merges them
  shards: 1
  shard: 0                          # this job's slice, in [0, shards)
  verify: 0                         # grid starts re-run through pipeline.sim.simulate to check agreement (or 'all')
  progress: true
  max_wall_s: 3600    # wall-clock budget of the whole command, s (null: none): past it the starts not yet
                      # done end solver_failed, counted in summary.json's budget.unfinished (docs/runs.md)

sim:
  t_end: 20.0

run:
  overwrite: true                   # a case's directory is named by the case: a re-run replaces its
                                    # earlier result as a whole (the files its run.json lists)

hydra:
  job:
    name: roa
  help:                        # `pendulum-repro roa --help`
    app_name: pendulum-repro roa
    template: |-
      pendulum-repro roa [--config-dir DIR] [-m] [key=value ...]

      The region of attraction of one closed loop: a grid of starting angles and rates (roa/grid),
      each simulated and classified (recovered, up but not settled, fallen, singular), plus a fine
      line search of the largest recoverable angle. Writes roa.csv, roa_line.csv, summary.json and the
      heat map (heatmap.png, .svg) into outputs/analysis/roa/<plant>/<actuator>/<controller>/ under
      the current folder; -m maps every controller of hydra.sweeper.params.

      == Options of each group (group=option) ==
      $APP_CONFIG_GROUPS
      == Common overrides ==
        controller=lqr                          the controller (default io_lyapunov)
        roa.grid.theta.n=25 roa.grid.theta_dot.n=25   a coarser grid
        sim.t_end=10                            the horizon of each start
        plant=two_wheel actuator=pwm_driver controller=servo_lqr roa/grid=two_wheel_psi roa.dt=null

      Every key with its value: pendulum-repro roa --cfg job [overrides]. docs/beyond.md; a cluster:
      docs/cluster.md; Hydra's own flags: --hydra-help.
  run:
    dir: outputs/analysis/roa/${hydra:runtime.choices.plant}/${hydra:runtime.choices.actuator}/${hydra:runtime.choices.controller}${roa_shard:${roa.shard},${roa.shards}}
  sweep:
    dir: outputs/analysis/roa
    subdir: ${hydra:runtime.choices.plant}/${hydra:runtime.choices.actuator}/${hydra:runtime.choices.controller}${roa_shard:${roa.shard},${roa.shards}}
  sweeper:
    params:
      controller: lqr,lqr_recomputed,io_linearization,io_lyapunov
  callbacks:
    roa_summary:
      _target_: pipeline.cli.roa.SummaryCallback
