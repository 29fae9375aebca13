"""Helpers shared by several test folders (importable as ``helpers.NAME``: tests/conftest.py
puts tests/ on sys.path)."""
