# How the report prints numbers: every table cell (HTML, Markdown, LaTeX), every claim check and
# every summary cell goes through pipeline/report/numbers.py, which reads this file.
# Not a Hydra group of the run config: loaded with pipeline.setup.config.report_settings("format").
# The CSV files keep full precision; only what is shown is rounded.

# significant digits of a measured or computed value, unless its quantity kind says otherwise
significant_digits: 4
# a value printed in scientific notation (magnitude below 1e-4, or too large for whole units) keeps at most
# this many significant digits, whatever the table asks: in these tables such a value is a residual, a
# difference or a tolerance (8.81e-05 beside 0.5676, not 8.8098e-05), and a table's extra digits are for its
# source values, which are printed in plain notation
scientific_digits: 3
# quantity kinds, by a piece of the column header (first match wins): their significant digits
kinds:
  - {match: "(%)", digits: 3}           # shares of runs or starts
  - {match: "[V]", digits: 4}           # voltages: 1 mV at 10 V
  - {match: "(V)", digits: 4}
  - {match: "[s]", digits: 3}           # times: 10 ms at 1 s
  - {match: "(s)", digits: 3}
# a value whose magnitude is below this, in a table, prints as 0 (the solver's tolerance level,
# not a measured quantity). Per table it may be set off (TableItem.zero_below = None).
zero_below: 1.0e-12
