# The minimum supply voltage table of the report (table 'min_supply_voltage'): read by
# pipeline/report/motor.py. Not a Hydra group of the run config: loaded with
# pipeline.setup.config.report_settings("supply"). The command's own defaults (0.05 V, every
# scenario and weighting) are in conf/supply_voltage.yaml.

# thesis figures whose row is bisected at report time: all of them since the compiled engine
# integrates the noise runs of Figs 12-13 across their 400 held samples without restarting. A row
# left out keeps the bracket of the runs the report makes anyway (the assumed supply falls, the
# unlimited peak holds), and the report prints the command that narrows it.
figures: [9, 10, 11, 12, 13]
# The supply the report compares the motor's armature voltage with, V. The PROJECT's assumption, not
# the thesis's: the thesis states no supply voltage (no "tensão de alimentação", no 12 V anywhere; its
# ch. 6 only suggests building a prototype). 12 V because it is a common rating for small brushed
# gearmotors of the class of Appendix A's motor (Ra = 34 ohm, Kt = 0.0122 N m/A, gear 48:1). The
# finding that does not depend on it is the least supply each scenario needs (table 'min_supply_voltage').
assumed_supply_v: 12.0
tol: 0.25   # V: bisect each row until its bracket [falls, holds] is narrower than this
