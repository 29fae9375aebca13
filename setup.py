# setuptools needs setup.py only for cffi_modules: it builds aerohook._core from
# shared_c during `pip install .`. All other metadata lives in pyproject.toml.
from setuptools import setup

setup(cffi_modules=["host/aerohook/_build_core.py:ffibuilder"])
