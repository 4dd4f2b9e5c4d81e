# The controller's force reaches the cart unchanged (the thesis's cart simulations).
name: ideal
force_limit: null  # N, > 0: the force is clipped to +/- force_limit (each input, in its unit); null = unlimited
