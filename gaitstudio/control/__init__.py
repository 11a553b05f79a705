"""The controller: the tick, the arrangement search, the body, stances, metrics."""
