# Encoders (docs/hardware.md): off. The controller sees the exact state (plus any signals.noise).
resolution: {}   # <state>: quantization step (the state's unit, > 0); add one with +sensors.resolution.x=1e-4
velocity: true         # true: the true velocities | difference: a filtered difference of the measured positions
                       # on the controller's grid (controller.sample_time, or delay.hold for a continuous law)
velocity_filter: 0.005 # s, >= 0: the difference's first-order low-pass time constant (0: the plain difference);
                       # chosen (about 32 Hz), not from a source
