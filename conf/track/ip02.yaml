# Track end stops at the Quanser IP02's travel: 0.814 m in all (the figure issue 26 gives; not checked
# here against Quanser's manual), the cart centred: stops at x = +/- 0.407 m.
defaults:
  - none
  - _self_
half_length: 0.407
