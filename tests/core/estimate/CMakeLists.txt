# tests of core/estimate
