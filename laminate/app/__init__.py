"""The app: command line, build pipeline, round-trip editor and the studio."""
