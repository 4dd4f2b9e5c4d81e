# The report's tuning study of (4.19) (thesis ch. 5): grids and rules, read by
# pipeline/report/claims.py and by the CLI sweeps of conf/sweep/ (`${report_grid:...}`).
# Not a Hydra group of the run config: loaded with pipeline.setup.config.report_settings("tuning").

# closed-loop eigenvalues of (4.19) at the origin scanned over one gain (others at the
# scenario's values) and bisected to the stability limit
boundary_grids:
  controller.k3: [1, 2, 4, 6, 8, 12, 16, 24, 32, 48, 64, 90]
  controller.k4: [0.5, 1, 2, 4, 6, 8, 12, 16]
  controller.c1: [10, 20, 40, 60, 70, 80, 90, 100, 120]
  # (4.12) asks only c2 > 0; (4.17) divides by c2, so the grid stays clear of 0
  controller.c2: [0.1, 0.2, 0.3, 0.5, 0.75, 1, 2, 4, 8]

# one-gain sweeps by simulation: the metric the thesis says the gain sets
sweep_t_end: 40.0          # s, long enough for the slowest settling in the grids below (k3 keeps its scenario's)
sweeps:
  k3: {param: controller.k3, figure: 11, grid: [12, 15, 20, 30, 45, 90, 180, 270],
       metric: settling_time_theta, ylabel: "pendulum settling time [s]", long: false}
  k4: {param: controller.k4, figure: 9, grid: [10, 12, 16, 24, 32, 64],
       metric: overshoot_x, ylabel: "cart overshoot [m]", long: true}
  c1: {param: controller.c1, figure: 9, grid: [2.5, 5, 10, 20, 40, 60, 80],
       metric: overshoot_x, ylabel: "cart overshoot [m]", long: true}
  c3: {param: controller.c3, figure: 9, grid: [3, 5, 7.5, 10, 15, 20, 25],
       metric: overshoot_x, ylabel: "cart overshoot [m]", long: true}
  c2: {param: controller.c2, figure: 9, grid: [0.75, 1, 1.5, 2, 4, 8],
       metric: settling_time_x, ylabel: "cart settling time [s]", long: true}

# a sweep shows an effect when its metric spans at least this over the holding points:
# overshoot_x in metres (5 mm: 1 % of Fig. 9's 0.5 m step), settling times as a fraction of the
# value at the nominal gain
effect_min_span: {overshoot_x: 0.005, settling_time_theta: 0.25, settling_time_x: 0.25}
# a trend ("rises/falls with k4") is named only when |Spearman ρ| >= this; below it, "no monotone trend"
trend_rho_min: 0.8

# Linear analyses of the loops (pipeline/analysis/poles.py, frequency.py; docs/linear.md)
linear:
  # root locus of (4.19) over c1 (Fig. 11's loop, others nominal): closed-loop eigenvalues at the origin
  root_locus_c1: {start: 1, stop: 120, n: 120}
  # stability map: largest Re(pole) of (4.19) over a k3 x k4 grid (log-spaced), others nominal
  stability_map:
    k3: {start: 0.5, stop: 300, n: 33}
    k4: {start: 0.25, stop: 64, n: 33}
  # Bode plots: log-spaced frequencies, rad/s
  bode_omega: {start: 1.0e-2, stop: 1.0e4, n: 600}
  # a cascade's inner loop counts as fast (transparent to the outer loop) when its bandwidth is
  # at least this many times the outer loop's gain crossover (a common rule of thumb: 5-10)
  bandwidth_separation: 5.0
  # the largest real part a pole map calls 'on the axis' when comparing pole sets, 1/s
  pole_match_tol: 1.0e-5
  # ch. 5: 'para c1 > 84, o sistema começa a oscilar de forma crescente' (claim T7's number)
  thesis_c1_limit: 84
  thesis_c1_band: 1.0     # the crossing counts as the thesis's when within 84 +/- this (claim T7's rule)

# an overshoot of the cart smaller than this counts as none (0): 0.2 % of the 0.5 m step, far
# below the settling band (max(2 %, 5 mm)); what the integrator leaves at a monotone approach
# (1e-11 ... 1e-7 m) is not an overshoot. A choice, stated in the claims T3-T5.
overshoot_floor_m: 0.001
