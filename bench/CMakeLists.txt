# Google Benchmark targets.
