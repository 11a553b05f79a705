"""The keyframe central pattern generator: state, maths, hot path, transitions."""
