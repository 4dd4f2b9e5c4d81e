# Track end stops (docs/hardware.md): off. The thesis's cart runs on an endless track.
half_length: null   # m, > 0: the cart's end stops at x = +/- half_length; reaching one ends the run 'track_limit'
stop: end           # end: reaching a stop ends the run; inelastic: the cart is held there (its velocity zeroed),
                    # the pendulum swinging on, until the force pulls it away; the run goes on
