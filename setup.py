# setuptools needs setup.py for what pyproject.toml cannot say; all other metadata
# lives in pyproject.toml.
# - cffi_modules: aerohook.core._core, the shared_c core, built during `pip install .`.
# - aerohook._fastcall: the buffer-protocol entry of aerohook.dynamics' per-call
#   functions and batches (it calls the C core through function pointers from
#   aerohook.core._core; batches run on its pthread workers).
# - aerohook.vision._vis: the vision pipeline's per-frame numerics after ArUco's detection
#   (edge fit, IPPE, pose choice, fused refinement, covariance, body pose), portable C99 in
#   host/aerohook/vision/csrc (x86 and the Raspberry Pi's aarch64 alike).
# - build_ext also builds the firmware host library (libah_fw.so, the firmware's C++
#   with the sim HAL) and the declarations Python reads into the package
#   (tools/build_fwlib.py), so an installed wheel needs no checkout. Not for an
#   editable install (`make setup`): there `make fwlib` builds build/host/libah_fw.so.
import pathlib
import sys

import numpy
from setuptools import Extension, setup
from setuptools.command.build_ext import build_ext

HERE = pathlib.Path(__file__).resolve().parent
VIS_SRC = "host/aerohook/vision/csrc"


class build_ext_and_fwlib(build_ext):
    def run(self):
        super().run()
        if self.inplace or getattr(self, "editable_mode", False):
            return
        self._prune()
        sys.path.insert(0, str(HERE / "tools"))
        try:
            import build_fwlib
        finally:
            sys.path.pop(0)
        build_fwlib.build(pathlib.Path(self.build_lib) / "aerohook")

    def _prune(self):
        """build/lib outlives a build: a module moved or an extension renamed since the
        last one would still be packed. Keep only what this build produced."""
        keep = {pathlib.Path(p).resolve() for p in self.get_finalized_command("build_py").get_outputs()}
        keep |= {pathlib.Path(p).resolve() for p in self.get_outputs()}
        for f in (pathlib.Path(self.build_lib) / "aerohook").rglob("*"):
            if f.is_file() and f.resolve() not in keep:
                f.unlink()


setup(cffi_modules=["host/aerohook/core/_build_core.py:ffibuilder"],
      ext_modules=[Extension("aerohook._fastcall",
                             [f"host/aerohook/{f}.c" for f in ("_fastcall", "_fastcall_arrays", "_fastcall_est",
                                                               "_fastcall_out", "_fastcall_pool")],
                             include_dirs=[numpy.get_include()],
                             depends=["host/aerohook/_fastcall.h", "host/aerohook/_fastcall_pool.h"],
                             extra_compile_args=["-O2", "-Wall", "-Wextra", "-pthread"], extra_link_args=["-pthread"]),
                   Extension("aerohook.vision._vis",
                             [f"{VIS_SRC}/{f}.c" for f in ("vis_module", "ah_vis_camera", "ah_vis_edges", "ah_vis_ippe",
                                                                  "ah_vis_pose")],
                             include_dirs=[numpy.get_include(), VIS_SRC], depends=[f"{VIS_SRC}/ah_vis.h"],
                             extra_compile_args=["-O2", "-Wall", "-Wextra"])],
      cmdclass={"build_ext": build_ext_and_fwlib})
