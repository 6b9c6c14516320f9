-- A quick look at the paper's protocol: its corners (60 and 120 deg, 0.3 and
-- 1.0 Hz), constant speed, no offset, once each: 4 trials.
mode("aquatic")
local n = sweep{amplitude = {60, 120}, freq = {0.3, 1.0}, rest = 10, settle = 5, measure = 10}
log("paper-quick:", n, "trials")
mode("aerial")
