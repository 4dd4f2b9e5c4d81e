"""Track end stops (config group ``track``, docs/hardware.md): the cart on a finite track.

The cart's position state (``plant.cart_state``) stays within ``+/- track.half_length``; reaching an
end stop ends the run with the outcome ``track_limit`` at that time, an event located like the fall
(the zero crossing of :func:`track_margin`). ``null``: an endless track, the thesis's runs unchanged.
"""
from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

from pipeline.core.validation import ConfigError, checked, mapping, setting


def track_margin(x, half_length):
    """Positive while the cart is between the stops, ``half_length - |x|``; its zero crossing is the
    end stop (``x`` a position, or an array of them)."""
    return half_length - abs(x)


def half_length(cfg: Mapping[str, Any] | None, plant) -> float:
    """``track.half_length`` checked (m, ``inf``: no stops); a plant without a cart refuses a track."""
    cfg = mapping("track", cfg, ("half_length",))
    value = setting(cfg, "half_length", "track")  # conf/track/none.yaml
    if value is None:
        return math.inf
    out = checked("track.half_length", value, "positive")
    if not plant.cart_state:
        raise ConfigError(f"track.half_length: plant {plant.name} has no cart on a track (set track=none)")
    return out
