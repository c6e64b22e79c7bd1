"""Environments: RGB gridworlds, the lava gridworld and the 7-DoF arm."""
