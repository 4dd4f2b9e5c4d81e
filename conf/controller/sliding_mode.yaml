# Sliding mode (Ackermann & Utkin 1998; pipeline/model/controllers/sliding_mode.py, docs/league.md):
# s = k'(x - r e_x), k' from Ackermann's formula on the Jacobian of plant.params at the upright,
# u = -(a + eta sat(s / boundary_layer)) / b through the model's control-affine terms (3.30).
name: sliding_mode
sliding_poles: [-2.0, -3.0, -4.0]   # eigenvalues of the motion on s = 0 (not from the source: chosen)
eta: 2.0               # reaching rate of s (s_dot = -eta outside the layer; k'B = 1, so ~ N)
boundary_layer: 0.2    # phi: inside |s| <= phi, s decays at eta / phi = 10 /s
b_guard: 0.1           # b(theta) below this fraction of b(0): the run ends 'singular'
