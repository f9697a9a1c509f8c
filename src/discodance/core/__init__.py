"""The bottom layer: types every package shares (batch, environment state and interface),
errors, and the run directory's files. It imports nothing else of discodance."""
