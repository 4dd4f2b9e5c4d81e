# LQR designed on the Jacobian of plant.params (4.1 recomputed), not on the printed matrices.
defaults:
  - lqr
  - _self_
linear_model: recomputed
