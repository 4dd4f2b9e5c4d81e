# Linear MPC (pipeline/model/controllers/mpc.py, docs/league.md): every sample_time the first input of a
# QP (OSQP) over `horizon` samples on the ZOH model, cost Q, R with the discrete Riccati P at the end,
# subject to |F| <= u_max and |x| <= x_max. Runs on the scipy engine (a QP per sample).
name: mpc
linear_model: recomputed   # printed: the (4.1) matrices | recomputed: the Jacobian of plant.params
Q: [1, 1, 1, 1]            # as controller=lqr (App. B)
R: 1
sample_time: 0.02          # s
horizon: 50                # samples (1 s)
u_max: 6.0                 # N: about the Appendix-A motor's stall force at the assumed 12 V supply
                           # (Keng/r Kt V/Ra = 6.04 N; the thesis states no supply, docs/dc-motor.md)
x_max: 0.4                 # m: the cart's track, +-0.4 m (the thesis states none; the issue's choice)
# the armature voltage the force asks of the motor that delivers it, |Va| <= va_max on the predicted
# speeds (pipeline/model/controllers/mpc.py): by default the supply of the motor actuator (actuator.v_max)
# and its constants; null (an ideal actuator, an unlimited supply): no such rows
va_max: ${oc.select:actuator.v_max,null}
motor: ${oc.select:actuator.motor,null}
tol: 1.0e-10               # OSQP's eps_abs = eps_rel (then polished): the QP's accuracy
