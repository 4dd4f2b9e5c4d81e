# Two-wheeled inverted pendulum, Rocha (2019) (1)-(28), in the document's form: c1 has no
# wheel inertia (Jw = 0). The document gives no numbers; these are the NXTway-GS robot's
# published parameters (Y. Yamamoto, "NXTway-GS Model-Based Design", 2008; SPEC sec. 4).
# Derived values are written out as numbers: L = H/2 with body height H = 0.144 m,
# Jpsi = M L^2 / 3. Body width W = 0.14 m and depth D = 0.04 m only enter the yaw
# (phi) dynamics, which this planar model does not have. Overriding M or L does not
# re-derive Jpsi: set each symbol you mean to change.
name: two_wheel
param_set: document       # document (Jw = 0) | nxtway_gs (plant=two_wheel_nxtway)
model: nonlinear          # nonlinear | linear (integrate the Jacobian (33) instead)
linear_model: recomputed  # the document prints no numeric A, B: only the recomputed Jacobian exists
params:
  m: 0.03         # wheel mass, kg
  R: 0.04         # wheel radius, m
  M: 0.6          # body mass, kg
  L: 0.072        # axle to body centre of mass = H/2, m
  Jpsi: 0.0010368 # body pitch inertia M L^2/3, kg m^2
  Jm: 1.0e-5      # DC motor rotor inertia, kg m^2
  Jw: 0.0         # wheel inertia: the document's c1 (10) leaves it out
  Rm: 6.69        # DC motor resistance, ohm
  Kb: 0.468       # DC motor back-EMF constant, V s/rad
  Kt: 0.317       # DC motor torque constant, N m/A
  n: 1.0          # gear ratio
  fm: 0.0022      # friction between body and motor, N m s/rad
  fw: 0.0         # friction between wheel and floor, N m s/rad
  g: 9.81         # m/s^2
initial_state: {theta: 0.0, psi: 0.0, theta_dot: 0.0, psi_dot: 0.0}   # rad, rad/s
