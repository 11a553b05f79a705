"""Planar geometry: convex polygons, support margins, runs of samples."""
