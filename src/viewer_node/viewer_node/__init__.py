"""Viewer of the simulated lab: the bridge's model posed from its state, as /tf, markers and Foxglove scenes."""
