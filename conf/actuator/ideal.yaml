# The controller's force reaches the cart unchanged (the thesis's cart simulations).
name: ideal
