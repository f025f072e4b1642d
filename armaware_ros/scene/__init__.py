"""Obstacle geometry: analytic and mesh signed distance fields, scene files."""
