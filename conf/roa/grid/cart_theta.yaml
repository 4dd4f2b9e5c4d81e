# Starts for the region of attraction: a grid over the pendulum angle and rate
# (other states from plant.initial_state). Odd counts put 0 on the grid.
# 101 x 101 = 10,201 starts: 1.8 deg by 0.1 rad/s cells.
theta: {min: "${deg:-90}", max: "${deg:90}", n: 101}
theta_dot: {min: -5.0, max: 5.0, n: 101}
