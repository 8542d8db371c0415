"""strongarm: smooth trajectories that let an arm carry more than its rated payload."""

__version__ = "0.1.0"
