# (4.19): u' = (nu - f4)/g4 - nu3 with nu3 from (4.17); variant "4.18" uses + nu3.
# Gains of ch. 5 / Appendix A.
name: io_lyapunov
variant: "4.19"
k3: 90
k4: 16
c1: 10
c2: 1
c3: 15
cos_guard: 0.01
