# u = -K (x - x_ref), K = lqr(A, B, Q, R) on the linear model named here (4.1-4.3, App. B).
name: lqr
linear_model: printed   # printed: the (4.1) matrices, as the thesis did | recomputed: Jacobian of plant.params
Q: [1, 1, 1, 1]         # diagonal (or a full 4x4); App. B: diag([1;1;1;1]) -- (4.2) prints a 3x3 identity
R: 1
