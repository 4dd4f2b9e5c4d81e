# Motor voltages through the robot's PWM driver, Rocha (2019) eq. (7): v = Gu (mu Vb - Vo).
# The command (V) becomes a duty Gu = v / (mu Vb - Vo); with limit: true the duty is
# clipped to [-1, 1], i.e. |v| <= mu Vb - Vo (8.087 V here). Constants of the NXTway-GS
# firmware (battery reading Vb in mV); the document names mu, Vb, Vo but gives no values.
name: pwm_driver
mu: 0.001089   # V per mV of battery reading
Vb: 8000       # battery reading, mV (held constant; the document writes Vb(t))
Vo: 0.625      # driver voltage drop, V
limit: true    # false: the voltage is never clipped
