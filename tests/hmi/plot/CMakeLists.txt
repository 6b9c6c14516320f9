# tests of hmi/plot
