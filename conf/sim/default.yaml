# Integration settings (scipy.integrate.solve_ivp), shared by every scenario.
t_end: 20.0          # s
dt_out: 0.01         # trajectory sample period, s
method: auto         # RK45; LSODA when the actuator is stiff (the DC motor); or any solve_ivp method
rtol: 1.0e-7
atol: 1.0e-9
max_step: null       # s; null = no limit
fall_angle_deg: 90   # |angle| past this is 'fallen'
stop_on_fall: true   # open-loop scenarios set false to watch the whole fall
