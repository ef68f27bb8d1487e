"""The walking MPC with adaptive step rotation (paper §II–IV)."""
