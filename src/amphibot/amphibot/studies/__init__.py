"""The studies: seed 000's and 001's experiments, the optimizer comparison, and what only they use."""
