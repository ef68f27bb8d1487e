"""MuJoCo simulation of the Talos humanoid: robot model loading and world composition."""
