# Open loop: the plant sees only signals.input.
name: none
