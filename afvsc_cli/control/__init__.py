"""Kinematic control laws, pure: one module per law (its configuration, step function and
registration), the registry, sliding surfaces, memberships, the command type."""
