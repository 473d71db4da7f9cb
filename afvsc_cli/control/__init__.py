"""Kinematic control laws: sliding surfaces, memberships, VSC and AFVSC, the rivals, the command type."""
