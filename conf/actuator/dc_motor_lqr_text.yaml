# As dc_motor_lqr, with the weights printed in the text (4.20): Q = diag(1e-8, 1e-5, 100).
# The text and the code (Appendix C) disagree by the sign of the first exponent; both are kept.
defaults:
  - dc_motor_lqr
  - _self_
variant: text_4.20
source: "cart_pendulum_thesis eq. (4.20)-(4.21); motor data Appendix A"
Q: [1.0e-8, 1.0e-5, 100]
