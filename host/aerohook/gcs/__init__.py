"""Ground station: telemetry state, the terminal dashboard, and link handling."""
