"""Training of the individual-strategy layer (torch and the simulator core: never imported at play time)."""
