"""Tools for the real vehicle's boards: the Teensy 4.0 image (memory report, checks),
flashing it, and the hex-file sanity checks the loader relies on.

Nothing here imports numpy or the C core: these run on a bench laptop and in CI.
"""
