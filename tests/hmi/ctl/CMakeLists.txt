# tests of hmi/ctl
