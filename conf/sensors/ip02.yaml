# The Quanser IP02's two quadrature encoders (Quanser 2003, setup_ip01_2_configuration.m, the script
# conf/plant/cart_pendulum_quanser_ip02.yaml cites as [Q2003a]): 1024 lines read in quadrature,
# 4096 counts per turn.
#   cart:     K_EC = Pr * N_pp / (4 * 1024), rack pitch Pr = 1e-2 / 6.01 m/tooth, N_pp = 56 teeth
#             = 2.27485e-5 m/count ("= 22.7485 um/count" in the script)
#   pendulum: K_EP = 2 pi / (4 * 1024) = 1.53398e-3 rad/count
# Only x and theta are measured: the velocities come from the controller (controller=lqg: its Kalman
# filter) or, with controller=lqr, from the true state (the textbook's full-state feedback).
defaults:
  - none
  - _self_
resolution:
  x: 2.27485e-5       # m per count
  theta: 1.53398e-3   # rad per count
