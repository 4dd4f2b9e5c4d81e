# Computational delay between reading the measurement and applying the controller's output
# (pipeline/model/delay.py, docs/hardware.md): off. Give one of samples and seconds.
samples: null   # whole number >= 0: the output acts this many controller.sample_time late (a sampled controller)
seconds: null   # s, >= 0: the output acts this late; a continuous law is then read on the grid `hold` and held
hold: 1.0e-3    # s: that grid, for a continuous law with seconds set (the hold lags by hold/2 on average)
