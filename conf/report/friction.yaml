# Coulomb friction's stick-slip events counted (issue 26 check (b); docs/hardware.md): each case a run's
# overrides, run on each engine. The friction levels are illustrative (no published IP02 value was found).
engines: [compiled, scipy]
cases:
  - name: "Fig. 5 release, cart 0.3 N"
    overrides: [scenario=fig05_release_5deg, plant.coulomb.cart=0.3, sim.t_end=10.0]
  - name: "Fig. 11 LQR release, cart 0.3 N (static 0.36 N)"
    overrides: [scenario=fig11_release_10deg, "plant.coulomb.cart={kinetic: 0.3, static: 0.36}", sim.t_end=20.0]
  - name: "Fig. 9 step, cart 0.3 N (static 0.36 N), pivot 1 mN m"
    overrides: [scenario=fig09_step_reference, "plant.coulomb.cart={kinetic: 0.3, static: 0.36}",
                plant.coulomb.pivot=0.001, sim.t_end=20.0]
  - name: "Fig. 9 step on inelastic stops at ±0.3 m"
    overrides: [scenario=fig09_step_reference, track.half_length=0.3, track.stop=inelastic, sim.t_end=10.0]
  - name: "at rest: 0.2 N below the 0.36 N breakaway, the hanging pendulum swinging (0.05 rad)"
    overrides: [scenario=fig05_release_5deg, plant.initial_state.theta=3.0915926535897933, plant.initial_state.x=0.1,
                signals.input.kind=constant, signals.input.offset=0.2,
                "plant.coulomb.cart={kinetic: 0.3, static: 0.36}", sim.t_end=5.0,
                sim.fall_angle_deg=270]   # hanging, swinging through 180 deg: not a fall
