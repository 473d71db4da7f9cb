"""Experiment files: the typed models of a YAML experiment and their loading; the models are re-exported here."""

from .experiment import *  # noqa: F403
