"""The scene around the arm and the arm's own geometry: shapes, distances, covers."""

from .scene import Box, Cylinder, Scene, Sphere

__all__ = ["Box", "Cylinder", "Scene", "Sphere"]
