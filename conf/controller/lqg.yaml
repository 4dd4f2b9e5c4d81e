# LQG (pipeline/model/controllers/lqg.py, docs/league.md): u = -K (x_hat - r e_x), K = lqr(A, B, Q, R),
# x_hat a Kalman-Bucy estimate from y = [x, theta] (3.30), L = lqe(A, B, C, QN, RN).
name: lqg
linear_model: recomputed        # the estimator's model: the Jacobian of plant.params (the printed (4.1) is not the plant)
Q: [1, 1, 1, 1]                 # the weights of controller=lqr (App. B), so that the rows compare
R: 1
process_noise: 1.0e-2           # QN: a force on the cart (G = B), N^2 s -- not in the source: chosen (docs/league.md)
measurement_noise: [1.0e-6, 1.0e-6]   # RN on x and theta: the thesis's noise power 1e-6 (sec. 5.3)
