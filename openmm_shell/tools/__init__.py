"""Tools: the benchmark and the speed-accuracy trade."""
