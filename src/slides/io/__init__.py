"""IO: YAML designs, result writers, plots. Nothing below this layer imports it."""
