# Swing-up from hanging and catch (pipeline/model/controllers/swing_up_catch.py, docs/league.md): energy
# control (Åström & Furuta 2000) on the pivot acceleration through collocated PFL, a centring term, then
# the LQR on the recomputed Jacobian inside a catch box, released outside a larger box (hysteresis).
# Not from the thesis: every number below is chosen.
name: swing_up_catch
Q: [1, 1, 1, 1]          # the catching LQR's weights (those of controller=lqr, App. B)
R: 1
force_max: 6.0           # N, |F| bound in the law: about the Appendix-A motor's stall force at the assumed 12 V
n: 0.5                   # the pivot acceleration bound n g of the paper's law
k: 100.0                 # energy gain (per unit of energy normalized by m g l)
k_x: 4.0                 # 1/s^2: centring of the cart, x_ddot += -k_x (x - r) - k_v x_dot
k_v: 2.0                 # 1/s
catch_angle: "${deg:20}" # catch inside |theta| < this and |theta_dot| < catch_rate ...
catch_rate: 2.0          # rad/s
release_angle: "${deg:40}"  # ... release outside |theta| > this or |theta_dot| > release_rate
release_rate: 5.0        # rad/s
gamma: 100.0             # 1/s: the mode state's rate
