"""The editor's model and its previews, transition predictions, gait synthesis."""
