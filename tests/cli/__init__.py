"""The thymio-fsm command: its options, its errors and its corpus of bad inputs."""
