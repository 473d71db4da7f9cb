"""The real robot: the ARCOS protocol codec, the port, the client, the control loop and session, the run log, the emulator."""
