# tests of core/geomag
