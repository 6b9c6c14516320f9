-- The paper's rowing protocol: theta 60-120 deg by 10, f 0.3-1.0 Hz by 0.1,
-- offsets 0/10/20 deg, constant speed and accelerated (alpha = 100, the
-- Profile Acceleration register: 100 x 214.577 rev/min^2 = 2145.77 deg/s^2),
-- 5 repetitions, 30 s rest: 7 x 8 x 3 x 2 x 5 = 1680 trials.
mode("aquatic")
sweep{
  amplitude = {60, 70, 80, 90, 100, 110, 120},
  freq = {0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0},
  offset = {0, 10, 20},
  accel = {0, 2145.77},
  reps = 5, rest = 30, settle = 10, measure = 20,
}
mode("aerial")
