"""The firmware's host build (libah_fw.so, loaded on first use) and the Python drivers of its C surface."""
