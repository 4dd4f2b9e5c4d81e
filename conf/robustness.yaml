# python -m pipeline.robustness [overrides]: Monte Carlo of one scenario and controller.
# python -m pipeline.robustness -m        : every controller below (launcher: conf/hydra/launcher/robustness_joblib.yaml).
# Noise seeds instead of parameters:
#   python -m pipeline.robustness -m robustness.study=noise \
#     scenario=fig12_noise_x_square,fig13_noise_x_theta_square controller=io_lyapunov
defaults:
  - config
  - override scenario: fig09_step_reference  # cart reference 0.5 m from rest (the multirun adds fig11)
  - override hydra/launcher: robustness_joblib   # conf/hydra/launcher/robustness_joblib.yaml (n_jobs)
  - _self_

robustness:
  n: 200              # Monte Carlo runs
  study: parameters   # parameters | noise | parameters+noise
  # parameters: the true plant perturbed (plant.perturbation.params), the controller nominal
  fraction: 0.2       # each parameter uniform in [1 - fraction, 1 + fraction]
  seed: 0             # run i: plant.perturbation.seed = seed + i
  # noise: run i draws every noise channel with seed (configured seed + i * number of channels)
  upright_deg: 2.0    # success: no event, and |angle(t_end)| <= upright_deg ...
  upright_rate: 0.2   # ... and |angle rate(t_end)| <= upright_rate (rad/s) ...
  cart_settle_m: 0.1      # ... and |x(t_end) - x_ref(t_end)| <= this (m; null: pendulum only;
                          # plants without a cart skip it) ...
  cart_settle_rate: 0.1   # ... and |x_dot(t_end)| <= this (m/s)
  dt: ${sim.batch_dt_max} # batch RK4 step, s (null: the largest <= sim.batch_dt_max that fits the signals)
  n_jobs: 1           # 200 runs are one chunk; the multirun runs controllers in parallel
  # one study over N jobs: -m robustness.shards=N 'robustness.shard=range(N)' (each job a
  # contiguous slice of the n runs, seeds as unsharded, in <case>/shard-<k>-of-<N>/); the
  # multirun summary (or pendulum-repro collect) merges them
  shards: 1
  shard: 0            # this job's slice, in [0, shards)
  progress: true
  max_wall_s: 3600    # wall-clock budget of the whole command, s (null: none): past it the runs not yet
                      # done end solver_failed, counted in summary.json's budget.unfinished (docs/runs.md)

run:
  overwrite: true                   # a case's directory is named by the case: a re-run replaces its
                                    # earlier result as a whole (the files its run.json lists)

hydra:
  job:
    name: robustness
  help:                        # `pendulum-repro robustness --help`
    app_name: pendulum-repro robustness
    template: |-
      pendulum-repro robustness [--config-dir DIR] [-m] [key=value ...]

      Monte Carlo robustness of one scenario and controller: every plant parameter perturbed (or the
      noise seeds drawn, robustness.study=noise), the controller keeping its nominal model; the
      fraction recovered and the spread of peaks and settling. Writes runs.csv and summary.json into
      outputs/analysis/robustness/<study>/<scenario>/<plant>/<actuator>/<controller>/ under the
      current folder; -m runs every case of hydra.sweeper.params.

      == Options of each group (group=option) ==
      $APP_CONFIG_GROUPS
      == Common overrides ==
        controller=lqr scenario=fig11_release_10deg   the case (default fig09_step_reference)
        robustness.n=50                               the number of samples

      Every key with its value: pendulum-repro robustness --cfg job [overrides]. docs/beyond.md;
      a cluster: docs/cluster.md; Hydra's own flags: --hydra-help.
  run:
    dir: outputs/analysis/robustness/${robustness.study}/${hydra:runtime.choices.scenario}/${hydra:runtime.choices.plant}/${hydra:runtime.choices.actuator}/${hydra:runtime.choices.controller}${roa_shard:${robustness.shard},${robustness.shards}}
  sweep:
    dir: outputs/analysis/robustness
    subdir: ${robustness.study}/${hydra:runtime.choices.scenario}/${hydra:runtime.choices.plant}/${hydra:runtime.choices.actuator}/${hydra:runtime.choices.controller}${roa_shard:${robustness.shard},${robustness.shards}}
  sweeper:
    params:
      scenario: fig09_step_reference,fig11_release_10deg
      controller: lqr,lqr_recomputed,io_linearization,io_lyapunov
  callbacks:
    robustness_summary:
      _target_: pipeline.cli.robustness.SummaryCallback
