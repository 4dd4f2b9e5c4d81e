# Cart-pendulum (3.29/3.30) with the Appendix A `Setup` values (the default set).
# M = 0.7374 - m, l = L/2 and J = m L^2 / 12 with rod length L = 0.478 m.
# Overriding m does not re-derive M, l or J: set each symbol you mean to change.
name: cart_pendulum
param_set: appendix_a
model: nonlinear            # nonlinear | linear (integrate the linearization instead)
linear_model: recomputed    # with model=linear: printed (4.1) | recomputed (Jacobian of these params)
params:
  M: 0.56755                # cart mass, kg
  m: 0.16985                # pendulum mass, kg
  l: 0.239                  # pivot to centre of mass, m
  J: 0.0032340006166666664  # pendulum inertia, kg m^2
  Beq: 5.4                  # cart viscous damping, N s/m
  Bp: 0.0024                # pivot viscous damping, N m s/rad
  g: 9.81                   # m/s^2
# Robustness studies: the *simulated* plant's params scaled by factors uniform in
# [1 - fraction, 1 + fraction] (numpy seed `seed`); the controller keeps the nominal model.
perturbation: {fraction: 0.0, seed: 0, params: [M, m, l, J, Beq, Bp]}
initial_state: {x: 0.0, x_dot: 0.0, theta: 0.0, theta_dot: 0.0}   # m, m/s, rad, rad/s
