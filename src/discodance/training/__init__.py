"""Training: the compiled chunks, the host loop, checkpoints and logs."""
