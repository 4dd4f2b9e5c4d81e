# Animations in the report (GIF, outputs/report/animations/): read by pipeline/report/animations.py.
# Not a Hydra group of the run config: loaded with pipeline.setup.config.report_settings("animations").
# Frames are the run interpolated at `frames` evenly spaced instants of [t_start, t_end];
# playback at `fps` frames per second (a GIF stores whole hundredths of a second a frame:
# choose fps among 10, 20, 25, 50 for exact timing; real time when (frames - 1) / fps = t_end - t_start).

height_px: 160          # every animation's height; the width follows (drawn to scale, equal axes)
cart_width: 0.15        # m, drawing only (the thesis gives no cart dimensions)
cart_height: 0.08       # m, drawing only
text_room: 0.2          # the label line on top, in rod lengths (2 l)

animations:
  animation_fig05:      # the fall through 180 deg, in real time
    figure: 5
    overrides: []
    label: "Fig. 5, open loop"
    t_start: 0.0
    t_end: 5.0
    frames: 101
    fps: 20
  animation_motor_fig10:  # one period of the square wave, twice real time
    figure: 10
    overrides: [actuator=dc_motor_lqr]
    label: "Fig. 10, DC motor"
    t_start: 0.0
    t_end: 20.0
    frames: 101
    fps: 10
  animation_swing_up_catch:  # the league's swing-up from hanging at rest and catch (docs/league.md), real time
    figure: 5
    overrides: [controller=swing_up_catch, "plant.initial_state.theta=3.141592653589793", sim.t_end=8]
    label: "Swing-up + catch"
    t_start: 0.0
    t_end: 8.0
    frames: 81
    fps: 10
