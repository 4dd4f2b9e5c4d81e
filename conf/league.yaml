# The controller league (pipeline/analysis/league.py, docs/league.md).
league:
  # sliding mode's chattering against its boundary layer: the thesis's Fig. 12 (noise on the
  # measured cart position), the command sampled every dt_out
  chattering:
    scenario: fig12_noise_x_square
    dt_out: 0.001                       # s: the grid the total variation is summed on
    boundary_layers: [0.005, 0.01, 0.03, 0.1, 0.3, 1.0]
