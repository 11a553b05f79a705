"""Gaits: the keyframe model, phases, files and footfall diagrams."""
