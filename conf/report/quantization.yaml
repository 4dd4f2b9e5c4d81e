# The limit cycle the encoders' quantization causes (issue 26 check (c); docs/hardware.md): Fig. 11's
# plant from a small offset, reference 0, under each controller, the IP02's encoder steps (sensors=ip02)
# scaled by each factor; the swings and period measured after the transient.
scenario: fig11_release_10deg
theta0: 0.02            # rad
t_end: 100.0            # s
t_from: 60.0            # s: the transient is over (the exact loop's swing there is below 1e-6 m)
controllers: [lqr, lqg]
scales: [0.015625, 1.0, 2.0]   # 1/64, 1, 2 times the IP02's steps
