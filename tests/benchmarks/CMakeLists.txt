# tests of benchmarks
