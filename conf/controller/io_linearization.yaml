# (4.7): u = (nu - f4)/g4, nu = -k3 theta - k4 theta_dot. The cart is left free.
name: io_linearization
k3: 90
k4: 16
cos_guard: 0.01   # the law is undefined at cos(theta) = 0; a run reaching |cos| < guard ends 'singular'
