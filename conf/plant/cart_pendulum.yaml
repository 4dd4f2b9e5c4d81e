# Cart-pendulum (3.29/3.30) with the Appendix A `Setup` values (the default set).
# M = 0.7374 - m and l = L/2 with rod length L = 0.478 m are written out as numbers: overriding m
# does not re-derive M, nor l. J is derived: the pendulum as a thin uniform rod of length L = 2 l,
# Appendix A line 7 `J = 1/12*m*L^2`, so plant.params.m=... or plant.params.l=... re-derives it.
# A measured (or any other) inertia replaces the formula: plant.params.J=0.0041 (docs/own-pendulum.md).
name: cart_pendulum
param_set: appendix_a
model: nonlinear            # nonlinear | linear (integrate the linearization instead)
linear_model: recomputed    # with model=linear: printed (4.1) | recomputed (Jacobian of these params)
params:
  M: 0.56755                # cart mass, kg
  m: 0.16985                # pendulum mass, kg
  l: 0.239                  # pivot to centre of mass, m
  J: ${rod_inertia:${.m},${.l}}  # pendulum inertia about its centre, kg m^2: m (2 l)^2 / 12 = 0.0032340006166666664
  Beq: 5.4                  # cart viscous damping, N s/m
  Bp: 0.0024                # pivot viscous damping, N m s/rad
  g: 9.81                   # m/s^2
# Coulomb friction with stick-slip (docs/hardware.md), next to Beq and Bp: off. Each element: null (off), a
# level (kinetic = static), or {kinetic, static} (static >= kinetic): the cart's in N, the pivot's in N m.
coulomb: {cart: null, pivot: null}
# Robustness studies: the *simulated* plant's params scaled by factors uniform in
# [1 - fraction, 1 + fraction] (numpy seed `seed`); the controller keeps the nominal model.
perturbation: {fraction: 0.0, seed: 0, params: [M, m, l, J, Beq, Bp]}
initial_state: {x: 0.0, x_dot: 0.0, theta: 0.0, theta_dot: 0.0}   # m, m/s, rad, rad/s
