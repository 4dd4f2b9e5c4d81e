# Root config for `python -m pipeline.run` and `python -m pipeline.linearize`.
# A scenario (conf/scenario/*.yaml) is a global-package config that picks the
# groups below with `override /group: choice` and sets signals and horizon.
defaults:
  - plant: cart_pendulum
  - actuator: ideal
  - track: none                          # end stops of the cart's track (conf/track, docs/hardware.md)
  - sensors: none                        # encoders: the measurement quantized (conf/sensors, docs/hardware.md)
  - delay: none                          # the controller's output applied late (conf/delay, docs/hardware.md)
  - controller: none
  - sim: default
  - _self_
  - scenario: null
  - override hydra/job_logging: stdout   # no run.log: a rejected command leaves nothing behind

scenario:
  name: adhoc
  figure: null
  source: null
  title: "Ad-hoc run (no scenario selected)"
  claim: null
  choices: {}

# A signal: kind none | constant | step | square | impulse (see pipeline/model/signals.py).
signals:
  reference: &signal           # commanded value of the plant's reference state (cart x)
    kind: none
    amplitude: 0.0             # step height; square-wave half swing
    offset: 0.0                # value before t0 (step, square) or always (constant)
    t0: 0.0                    # s
    period: 1.0                # square wave, s
    area: 0.0                  # impulse area (N s for a force)
    width: 1.0                 # impulse width, s
  input: *signal               # added to the controller's output (open-loop push, force step)
  noise: {}                    # <state>: {power, sample_time, seed}, added to that measurement;
                               # add a channel with +signals.noise.<state>={...}

metrics:
  ref_band_rel: 0.02           # settling band: 2 % of the reference move ...
  ref_band_abs: 0.005          # ... but at least 5 mm
  angle_band_deg: 0.5          # pendulum settles within +/- 0.5 deg of upright

# Where a run's files go (docs/runs.md). A run directory that already holds files is
# refused (exit 2) unless run.overwrite=true: then the earlier run's files (listed in its
# run.json) are replaced; files of anyone else are left alone.
run:
  overwrite: false

hydra:
  run:                         # ${run_stamp:} = start time to the microsecond + pid: unique
    dir: outputs/runs/${scenario.name}/${run_stamp:}
  sweep:
    dir: outputs/multirun/${run_stamp:}
    subdir: ${hydra.job.num}
  output_subdir: null          # the task writes config.yaml itself, after validation
  job:
    chdir: false
  callbacks:
    run_dirs:                  # creates/claims the run dir, lists a multirun's failed jobs
      _target_: pipeline.cli.common.RunDirs
  help:                        # `pendulum-repro run --help` (the config itself: --cfg job)
    app_name: pendulum-repro run
    template: |-
      pendulum-repro run [--config-dir DIR] [-m] [key=value ...]

      Simulates one closed loop (a scenario: plant, actuator, controller, signals, horizon), prints
      its outcome, peaks and settling times, and writes trajectory.csv, metrics.json, config.yaml,
      overrides.yaml and run.json into outputs/runs/<scenario>/<start time>/ under the current
      folder (hydra.run.dir=DIR puts them elsewhere; a sweep goes under outputs/multirun/).

      == Options of each group (group=option) ==
      $APP_CONFIG_GROUPS
      == Common overrides ==
        scenario=fig09_step_reference     a thesis figure (fig04..fig13) or a two-wheel case (tw_*)
        controller=lqr                    another controller; controller.c1=60: one of its gains
        plant=cart_pendulum_table1        another parameter set; plant.params.M=2.0: one parameter
        actuator=dc_motor_lqr             the DC motor between controller and cart (docs/dc-motor.md)
        sim.t_end=5  sim.engine=scipy     the horizon; the reference integrator
        -m controller.c1=10,50,90         a sweep: one run per value
        --config-dir DIR scenario=mine    a scenario of your own in DIR/scenario/ (docs/own-pendulum.md)

      Every key with its value: pendulum-repro run --cfg job [overrides]. Keys: docs/usage.md;
      run directories: docs/runs.md; Hydra's own flags: --hydra-help.
