# Track end stops (docs/hardware.md): off. The thesis's cart runs on an endless track.
half_length: null   # m, > 0: the cart's end stops at x = +/- half_length; reaching one ends the run 'track_limit'
