"""Command-line entry points (thin shells over the core)."""
