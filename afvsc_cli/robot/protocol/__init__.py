"""The Pioneer ARCOS protocol, pure: framing and commands, a streaming parser, SIPs, odometry.

Nothing here does I/O; every function takes and returns bytes or numbers. The reference is
docs/protocol.md (section numbers in the docstrings are its sections).
"""
