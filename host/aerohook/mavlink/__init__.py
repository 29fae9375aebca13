"""MAVLink on the host: the aerohook dialect and tlog files."""
