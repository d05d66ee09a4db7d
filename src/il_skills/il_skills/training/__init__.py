"""Training of the basic skills (torch and the simulator core: never imported at play time)."""
