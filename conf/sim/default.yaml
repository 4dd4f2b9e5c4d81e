# Integration settings, shared by every scenario.
engine: compiled     # compiled: numba Dormand-Prince 5(4) (pipeline/sim/compiled.py, docs/engines.md);
                     # scipy: solve_ivp piece by piece, the reference. A setup without a compiled form
                     # falls back to scipy, and metrics.json's engine says which one ran
batch_engine: compiled  # many runs at once (ROA, robustness, pipeline.sim.batch.simulate_batch): compiled:
                        # numba RK4, runs in parallel threads (pipeline/sim/compiled_batch.py); numpy: arrays
                        # over runs. A loop without a compiled batch form runs on numpy (docs/engines.md)
t_end: 20.0          # s
batch_dt_max: 0.005  # s: the batch engines' RK4 step (roa.dt, robustness.dt) and, where those are null,
                     # the ceiling of the step fitted to the signals (pipeline.sim.batch.auto_dt)
dt_out: 0.01         # trajectory sample period, s (<= t_end; the run's end is always a row)
method: auto         # scipy engine: RK45; LSODA when the actuator is stiff (the DC motor); or any solve_ivp
                     # method (the compiled engine runs auto and RK45 as Dormand-Prince 5(4); a method
                     # named here, LSODA included, falls back to scipy with a note)
rtol: 1.0e-7         # >= 1e-13 (scipy silently raises anything below 100 machine epsilons)
atol: 1.0e-9
max_step: null       # s; null = no limit
fall_angle_deg: 90   # |angle| at or past this is 'fallen' (a start past it: fallen at t = 0)
stop_on_fall: true   # open-loop scenarios set false to watch the whole fall (true/false only)
max_wall_s: 600      # wall-clock budget of one run, s: past it the run ends 'solver_failed' (null: none)
# Work a run may ask for, checked before anything runs: a command asking for more is refused
# with 'error: <key> ...' naming the key that asks for it (docs/bad-input.md).
limits:
  samples: 1.0e7     # trajectory rows: t_end / dt_out + 1
  memory: 2.0e9      # bytes a single run may take for its trajectory: rows x columns x ~100 B (measured:
                     # a run's peak memory grows ~620 B a row with the cart's 7 columns; docs/runs.md)
  pieces: 1.0e6      # held pieces integrated one by one: square-wave half periods, noise samples,
                     # a sampled controller's periods (each costs a solver start, ~0.1-1 ms)
  steps: 1.0e7       # solver steps at least: t_end / max_step (each ~20-100 us); a batch's fixed
                     # steps per run: t_end / roa.dt or robustness.dt
  switches: 1.0e5    # Coulomb friction's stick-slip switches in one run (plant.coulomb): past it the run ends
                     # 'solver_failed' (the friction chatters); also the size of the engines' switch log
  runs: 1.0e7        # runs of one batch: ROA grid starts (the whole grid, also when sharded: each
                     # job builds every start, then takes its slice) and line starts, Monte Carlo
                     # samples (each a row in memory and in roa.csv / runs.csv)
