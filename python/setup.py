"""Installs the Python package obstab: pip install --no-build-isolation ./python (docs/python.md).

The compiled extension obstab._obstab comes from one of two places:
  * OBSTAB_EXTENSION=<path of _obstab*.so>: an extension already built by the project's CMake
    build (-DOBSTAB_BUILD_PYTHON=ON, e.g. the preset release: build/release/python/obstab/), copied
    into the package;
  * otherwise CMake builds it: the source tree around this directory is configured in the build's
    temporary directory (Release, tests and examples off) and the target _obstab is built.
Nothing is downloaded: the build uses the installed Debian packages (setuptools, wheel, pybind11-dev,
python3-dev, the C++ dependencies of obstab).
"""

import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

from setuptools import Extension, setup
from setuptools.command.build_ext import build_ext

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent


def project_version():
    cmake = ROOT / "CMakeLists.txt"
    if cmake.is_file():
        m = re.search(r"project\(obstab VERSION (\S+)", cmake.read_text())
        if m:
            return m.group(1)
    return os.environ.get("OBSTAB_VERSION", "0.0.0")


class CMakeBuild(build_ext):
    def build_extension(self, ext):
        target = Path(self.get_ext_fullpath(ext.name))
        target.parent.mkdir(parents=True, exist_ok=True)
        prebuilt = os.environ.get("OBSTAB_EXTENSION")
        if prebuilt:
            if not Path(prebuilt).is_file():
                sys.exit(f"error: OBSTAB_EXTENSION = {prebuilt}: no such file")
            shutil.copyfile(prebuilt, target)
            return
        if not (ROOT / "CMakeLists.txt").is_file():
            sys.exit(f"error: {ROOT}: not the obstab source tree (no CMakeLists.txt); "
                     "set OBSTAB_EXTENSION to a built _obstab extension")
        build_dir = Path(self.build_temp).resolve() / "cmake"
        configure = ["cmake", "-S", str(ROOT), "-B", str(build_dir), "-DCMAKE_BUILD_TYPE=Release",
                     "-DOBSTAB_BUILD_PYTHON=ON", "-DOBSTAB_BUILD_CLI=ON", "-DOBSTAB_BUILD_TESTS=OFF",
                     "-DOBSTAB_BUILD_EXAMPLES=OFF", "-DOBSTAB_WERROR=OFF",
                     f"-DPython3_EXECUTABLE={sys.executable}"]
        if shutil.which("ninja"):
            configure += ["-G", "Ninja"]
        subprocess.run(configure, check=True)
        jobs = os.environ.get("CMAKE_BUILD_PARALLEL_LEVEL", str(os.cpu_count() or 1))
        subprocess.run(["cmake", "--build", str(build_dir), "--target", "_obstab", "-j", jobs], check=True)
        built = sorted((build_dir / "python" / "obstab").glob("_obstab*.so"))
        if not built:
            sys.exit(f"error: the CMake build left no _obstab*.so in {build_dir / 'python' / 'obstab'}")
        shutil.copyfile(built[0], target)


setup(
    name="obstab",
    version=project_version(),
    description="Small-signal stability analysis of sensorless motor-drive observers",
    license="see LICENSE of the obstab source tree",
    python_requires=">=3.9",
    install_requires=["numpy"],
    packages=["obstab"],
    package_data={"obstab": ["*.pyi", "py.typed"]},
    ext_modules=[Extension("obstab._obstab", sources=[])],
    cmdclass={"build_ext": CMakeBuild},
    zip_safe=False,
)
