"""The node graph as processes: launch and supervise it, record its topics, measure it."""
