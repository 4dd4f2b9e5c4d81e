# As cart_theta, coarser, with the cart's initial position as a third axis
# (the heatmap then shows the fraction of cart positions recovered from).
theta: {min: "${deg:-90}", max: "${deg:90}", n: 61}
theta_dot: {min: -5.0, max: 5.0, n: 41}
x: {min: -1.0, max: 1.0, n: 5}
