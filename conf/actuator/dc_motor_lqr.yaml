# DC motor (3.36) in the loop under the motor LQR of Appendix C, with the code's weights
# Q = diag(1e8, 1e-5, 100) on [torque integral, omega, ia], R = 1e-2.
# The coupling motor <-> cart is not in the thesis (lost Simulink diagram, Appendix H);
# this is the choice of SPEC sec. 2, documented in pipeline/model/actuators.py (DCMotorLQR):
#   omega = (Keng/r) x_dot, F_delivered = (Keng/r) Kt ia, tau_ref = F_cmd r / Keng,
#   dz/dt = Kt ia - tau_ref, Va = -K [z, omega, ia] clipped to +/- v_max.
name: dc_motor_lqr
variant: appendix_c_code
source: "cart_pendulum_thesis Appendix C (lines 15-16); motor data Appendix A"
Q: [1.0e8, 1.0e-5, 100]
R: 1.0e-2
reflect_inertia: false  # true: add Jm (Keng/r)^2 = 0.706 kg to the cart mass and Bm (Keng/r)^2 = 1.92 N s/m to Beq
v_max: null             # supply limit on |Va|, V; null = unlimited
anti_windup: none       # none: the torque integral winds up while Va clips (the thesis shows no anti-windup);
                        # conditional: it holds while Va clips and integrating would clip further (needs v_max)
speed_state: x_dot      # the plant state the wheel turns with
motor:                  # Appendix A (`Setup` lines 23-30)
  Ra: 34.2387           # armature resistance, ohm
  La: 0.0363            # armature inductance, H
  Kg: 0.0122            # back-EMF constant, V s/rad
  Kt: 0.0122            # torque constant, N m/A (Appendix A: Kt = Kg)
  Bm: 9.6319e-7         # viscous friction, N m s/rad
  Jm: 3.5428e-7         # rotor inertia, kg m^2
  Keng: 48              # gear ratio
  wheel_diameter: 0.068 # m
