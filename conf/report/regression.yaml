# The figure regression's tolerance rule (docs/regression.md): read by pipeline/testing/golden.py
# (make baselines, tests/test_figures.py). Not a Hydra group: loaded with
# pipeline.setup.config.report_settings("regression"). Every golden file records the values it was
# measured with (provenance), and the tests check them against these.
ulps: 4                # relative size of the rounding-level perturbations of gains, parameters, weights (ulp)
x0_delta: 1.0e-12      # absolute perturbation of each initial state (its units)
safety_factor: 10.0    # tolerance = safety_factor x the measured spread ...
floor_ulps: 16         # ... but at least floor_ulps ulp of the quantity's magnitude,
floor_abs: 1.0e-12     # ... and at least floor_abs
