# The files each static figure of the report is saved in (outputs/report/figures/): read by
# pipeline/report/report.py. Not a Hydra group of the run config: loaded with
# pipeline.setup.config.report_settings("figures").
# png is what index.html and report.md embed (required); svg is the vector copy linked beside it.
# Each format is a separate draw of the figure: without svg a cold report draws its figures in
# about two thirds of the CPU time (docs/performance.md). Animations are GIFs either way.

formats: [png, svg]
