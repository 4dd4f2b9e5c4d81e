# Root config of `python -m pipeline.linearize`: the run config, written elsewhere.
defaults:
  - config
  - _self_

hydra:
  run:
    dir: outputs/linearize/${now:%Y-%m-%d_%H-%M-%S}
