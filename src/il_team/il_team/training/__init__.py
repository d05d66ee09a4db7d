"""Training of the team-strategy layer (the simulator core and torch-free numpy: never imported at play time)."""
