# Servo LQR of the NXTway-GS robot (SPEC sec. 4): u = -K [x - r e_theta; xi],
# xi = int (theta - theta_ref) dt, K = lqr(A_a, B_a, Q, R) on the Jacobian (33) augmented
# with the integrator. K is 2 x 5 over [theta, psi, theta_dot, psi_dot, int_theta_err].
name: servo_lqr
linear_model: recomputed           # the Jacobian of plant.params at the upright
Q: [1, 6.0e5, 1, 1, 400]           # NXTway-GS weights: diag(1, 6e5, 1, 1, 4e2)
R: [1000, 1000]                    # 1e3 * I2
sample_time: null                  # null: continuous law | 0.004: NXTway-GS's 4 ms, ZOH
discretization: continuous_gain    # sampled: continuous_gain (the continuous K, as NXTway-GS) | dlqr (c2d + dlqr)
