# Two-wheeled pendulum (Rocha 2019): body pitch psi and its rate; wheel states from
# plant.initial_state. Use with plant=<two-wheel plant> controller=<its balance controller>
# roa.dt=null (the servo LQR is sampled every 4 ms: the step must divide it).
psi: {min: "${deg:-90}", max: "${deg:90}", n: 101}
psi_dot: {min: -5.0, max: 5.0, n: 101}
