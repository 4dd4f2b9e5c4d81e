# The minimum supply voltage table of the report (table 'min_supply_voltage'): read by
# pipeline/report/motor.py. Not a Hydra group of the run config: loaded with
# pipeline.setup.config.report_settings("supply"). The command's own defaults (0.05 V, every
# scenario and weighting) are in conf/supply_voltage.yaml.

# thesis figures whose row is bisected at report time: all of them since the compiled engine
# integrates the noise runs of Figs 12-13 across their 400 held samples without restarting. A row
# left out keeps the bracket of the runs the report makes anyway (12 V falls, the unlimited peak
# holds), and the report prints the command that narrows it.
figures: [9, 10, 11, 12, 13]
tol: 0.25   # V: bisect each row until its bracket [falls, holds] is narrower than this
