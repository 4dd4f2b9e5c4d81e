# The swing-up check of Åström & Furuta (2000) (pipeline/analysis/swing_up.py, docs/swing-up.md):
# the ideal pendulum driven by its pivot's acceleration |u| <= n g, from hanging at rest.
g: 9.81          # m/s^2
l: 1.0           # pivot to the point mass, m (the swing count does not depend on it)
# gain of u = sat(k (E - E0) sign(theta_dot cos theta)), m/s^2 per unit of energy normalized by m g l
# (hanging is E = -2). Large, so that u stays at its bound until E is near E0: the paper's
# analysis is for that regime (docs/swing-up.md gives what a small k changes)
k: 1000.0
reach_below: 1.0e-6   # "reached": E >= E0 - this
t_max: 60.0           # s: a run that has not reached E0 by then counts as not reached
# scipy solve_ivp's method: LSODA counts the same swings and bisects the same boundary as RK45 at these
# tolerances in two thirds of the CPU (docs/performance.md); u switches sign at each reversal, where a
# Runge-Kutta step that straddles it is rejected
method: LSODA
rtol: 1.0e-10
atol: 1.0e-12
max_step: 0.1         # s, about a twentieth of a swing: no step may jump over two reversals (a
                      # test checks the staircase is the same at 0.01)
n_grid: {start: 0.2, stop: 2.0, num: 91}
boundary: {bracket: [1.2, 1.5], tol: 1.0e-4}
