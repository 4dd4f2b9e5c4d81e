# The largest input delay the thesis's LQR loop survives (pipeline/analysis/delay.py, docs/delay.md):
# K designed on the printed (4.1) with Q = I4, R = 1, simulated on the printed (4.1) with u(t) = -K x(t - tau).
x0: [0.0, 0.0, 0.08726646259971647, 0.0]   # x, x_dot, theta = 5 deg, theta_dot: Fig. 6's start
t_end: 15.0            # s
window: 3.0            # s, about five periods of the oscillation at the margin (10.4 rad/s): the envelope
steps_per_delay: 50    # RK4 steps per delay (about 2 ms at the margin; 100 and 200 give the same delay to 1e-4 s)
bracket: [0.01, 0.5]   # s
tol: 1.0e-4            # s
max_relative_difference: 0.05   # the simulated critical delay within 5 % of PM / omega_c
# the same loop simulated by the project's engine with delay.seconds (pipeline.analysis.delay.engine_critical_delay):
# the printed (4.1) plant under the LQR designed on it, Fig. 6's start; its output held on delay.hold (conf/delay)
engine_scenario: fig06_lqr_linear_theta5
