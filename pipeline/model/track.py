"""Track end stops (config group ``track``, docs/hardware.md): the cart on a finite track.

The cart's position state (``plant.cart_state``) stays within ``+/- track.half_length``; reaching an
end stop ends the run with the outcome ``track_limit`` at that time, an event located like the fall
(the zero crossing of :func:`track_margin`). ``null``: an endless track, the thesis's runs unchanged.
"""
from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

from pipeline.core.validation import ConfigError, checked, choice, mapping, setting

STOPS = ("end", "inelastic")


def stop_kind(cfg: Mapping[str, Any] | None, half: float, x0: float) -> str:
    """``track.stop`` checked: ``end`` (reaching a stop ends the run ``track_limit``) or ``inelastic`` (the
    cart held at the stop, the pendulum swinging on: pipeline.model.friction), which needs the stops
    (``track.half_length``) and a start between them (``x0``)."""
    kind = choice("track.stop", setting(mapping("track", cfg), "stop", "track"), STOPS)  # conf/track/none.yaml
    if kind == "inelastic":
        if not math.isfinite(half):
            raise ConfigError("track.stop=inelastic needs the end stops: set track.half_length (or track=ip02)")
        if not abs(x0) < half:
            raise ConfigError(f"track.stop=inelastic: the start plant.initial_state.x={x0:g} is not between the "
                              f"stops at +/- track.half_length={half:g}")
    return kind


def track_margin(x, half_length):
    """Positive while the cart is between the stops, ``half_length - |x|``; its zero crossing is the
    end stop (``x`` a position, or an array of them)."""
    return half_length - abs(x)


def half_length(cfg: Mapping[str, Any] | None, plant) -> float:
    """``track.half_length`` checked (m, ``inf``: no stops); a plant without a cart refuses a track."""
    cfg = mapping("track", cfg, ("half_length", "stop"))
    value = setting(cfg, "half_length", "track")  # conf/track/none.yaml
    if value is None:
        return math.inf
    out = checked("track.half_length", value, "positive")
    if not plant.cart_state:
        raise ConfigError(f"track.half_length: plant {plant.name} has no cart on a track (set track=none)")
    return out
