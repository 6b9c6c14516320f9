# tests of hmi/simrun
