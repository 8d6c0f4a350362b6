"""Media: clips, snapshot strips and figures of runs, rendered headless."""
