# Encoders (docs/hardware.md): off. The controller sees the exact state (plus any signals.noise).
resolution: {}   # <state>: quantization step (the state's unit, > 0); add one with +sensors.resolution.x=1e-4
