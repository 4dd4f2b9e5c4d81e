# Cart-pendulum with the Table 1 values. Note l = 0.478 m is the *rod length* of
# Appendix A used as the distance to the centre of mass (Appendix A uses L/2).
defaults:
  - cart_pendulum
  - _self_
param_set: table1
params:
  M: 0.5676
  m: 0.16985
  l: 0.478
  J: 0.0032
  Beq: 5.4
  Bp: 0.0024
  g: 9.81
