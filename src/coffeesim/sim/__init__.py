"""The simulation: its world, set-up checks, step loop, guards and checkpoints."""
