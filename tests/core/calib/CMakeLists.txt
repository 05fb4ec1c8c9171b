# tests of core/calib
