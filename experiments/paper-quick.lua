-- make demo: the paper's experiment in a few minutes. Aquatic (the joints
-- melted in air; aalr sim then puts the robot into a 20 degC tank, heaters
-- on), a small amplitude x frequency grid at the corners of the paper's (60
-- and 120 deg, 0.3 and 1.0 Hz: its baseline, 13 mm/s, and the best of its
-- constant-speed grid, 42 mm/s), its best accelerated point (110 deg, 1.0
-- Hz, alpha = 100: 46 mm/s) and its best offset point (110 deg, 1.0 Hz, 20
-- deg: 77 mm/s), once each; then back to aerial through the freeze and the
-- stiffness probe. A demo, not the protocol (paper-full.lua is).
--
-- The robot rows on from one trial to the next, without the paper's rests:
-- a stop leaves the arms at a stroke end, and the next trial's approach to
-- its +amplitude/2, at the homing speed (30 deg/s), took up to 4 s of a 3 s
-- settle (the accelerated and offset points, after a 1 Hz trial, read 32
-- and 40 mm/s where the model settles at 48.5 and 49.5). Rowing on, a new
-- stroke begins at the next stroke boundary, and the body settles within
-- one cycle of it (per-cycle means from the second cycle on within 1 mm/s of
-- aalr-model point's). So each settle is the wait for that boundary (half
-- a period of the stroke before; from rest, the ~1.1 s approach) plus one
-- cycle, and each measure is whole cycles (one at 0.3 Hz, two at 1 Hz), so
-- a mean is the stroke's and not that of the phase it ends at.
--
-- A fresh start's joints are of unknown phase: the supervisor takes them to
-- aerial first (homed, frozen, probed).
local slow = 1 / 0.3
mode("aerial")
mode("aquatic")
trial{amplitude = 60, freq = 0.3, settle = 1.1 + slow, measure = slow, label = "grid"}
trial{amplitude = 120, freq = 0.3, settle = slow / 2 + slow, measure = slow, label = "grid"}
trial{amplitude = 120, freq = 1.0, settle = slow / 2 + 1, measure = 2, label = "grid"}
trial{amplitude = 60, freq = 1.0, settle = 1.5, measure = 2, label = "grid"}
trial{amplitude = 110, freq = 1.0, accel = 2145.77, settle = 1.5, measure = 2,
      label = "accelerated"}
trial{amplitude = 110, freq = 1.0, offset = 20, settle = 1.5, measure = 2, label = "offset"}
log("paper-quick: 6 trials")
mode("aerial")
