# The two-wheeled pendulum as the NXTway-GS model has it (Yamamoto 2008): c1 also holds
# 2 Jw, the wheels' own inertia, with Jw = m R^2 / 2 = 0.03 * 0.04^2 / 2 = 2.4e-5 kg m^2
# (a uniform disc). Everything else as plant=two_wheel.
defaults:
  - two_wheel
  - _self_
param_set: nxtway_gs
params:
  Jw: 2.4e-5
