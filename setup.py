# setuptools needs setup.py only for cffi_modules: it builds aerohook.core._core from
# shared_c during `pip install .`. All other metadata lives in pyproject.toml.
# aerohook._fastcall is the buffer-protocol entry of aerohook.dynamics' per-call
# functions (it calls the C core through function pointers from aerohook.core._core).
import numpy
from setuptools import Extension, setup

setup(cffi_modules=["host/aerohook/core/_build_core.py:ffibuilder"],
      ext_modules=[Extension("aerohook._fastcall", ["host/aerohook/_fastcall.c"], include_dirs=[numpy.get_include()],
                             extra_compile_args=["-O2", "-Wall", "-Wextra"])])
