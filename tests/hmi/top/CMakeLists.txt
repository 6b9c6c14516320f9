# tests of hmi/top
