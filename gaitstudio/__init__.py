"""gaitstudio: keyframe-CPG gait design and live, stable gait transitions."""
