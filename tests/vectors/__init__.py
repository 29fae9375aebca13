"""Reference vectors computed by independent libraries (scipy & co.).

Each module here exposes ``make() -> dict[str, np.ndarray]``. pytest uses them
directly and ``write_c_headers.py`` writes the same numbers into C headers for the
shared_c unit tests (host and Cortex-M7 under qemu). Nothing here comes from
aerohook's own output.
"""
