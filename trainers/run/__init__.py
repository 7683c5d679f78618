"""A run: its config, spec, seed blocks, folder, checkpoints, integrity digests, metrics and plots."""
