-- make demo: the paper's experiment in a few minutes. Aquatic (the joints
-- melted in air; aalr sim then puts the robot into a 20 degC tank, heaters
-- on), a small amplitude x frequency grid at the corners of the
-- paper's (60 and 120 deg, 0.3 and 1.0 Hz: its baseline, 13 mm/s, and the
-- best of its constant-speed grid, 42 mm/s), its best accelerated point
-- (110 deg, 1.0 Hz, alpha = 100: 46 mm/s) and its best offset point (110
-- deg, 1.0 Hz, 20 deg: 77 mm/s), once each; then back to aerial through the
-- freeze and the stiffness probe. Short settle/measure times: a demo, not
-- the protocol (paper-full.lua is). A fresh start's joints are of unknown
-- phase: the supervisor takes them to aerial first (homed, frozen, probed).
mode("aerial")
mode("aquatic")
local n = sweep{amplitude = {60, 120}, freq = {0.3, 1.0}, rest = 1, settle = 3, measure = 4}
rest(1)
trial{amplitude = 110, freq = 1.0, accel = 2145.77, settle = 3, measure = 4,
      label = "accelerated"}
rest(1)
trial{amplitude = 110, freq = 1.0, offset = 20, settle = 3, measure = 4, label = "offset"}
log("paper-quick:", n + 2, "trials")
mode("aerial")
