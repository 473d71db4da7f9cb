"""afvsc: adaptive fuzzy variable structure trajectory tracking for differential robots."""

__version__ = "0.1.0"
