# The DC motor (3.36) on its own: state [omega, ia], input Va, outputs omega and ia.
# e.g. python -m pipeline.run plant=dc_motor signals.input.kind=constant signals.input.offset=12
name: dc_motor
param_set: appendix_a
model: nonlinear
linear_model: recomputed  # with model=linear: the Jacobian of these params (the only linear model it has)
params:                 # Appendix A (`Setup` lines 23-30)
  Ra: 34.2387
  La: 0.0363
  Kg: 0.0122
  Kt: 0.0122
  Bm: 9.6319e-7
  Jm: 3.5428e-7
  Keng: 48
  wheel_diameter: 0.068
initial_state: {omega: 0.0, ia: 0.0}
