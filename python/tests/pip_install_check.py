"""ctest python.pip_install: `pip install --no-build-isolation` of the package, offline.

Usage: pip_install_check.py <python source dir> <built _obstab extension>

Copies the package's source directory (and the top-level CMakeLists.txt, for the version) into a
temporary directory, creates a virtual environment with the system's site packages (Debian's
numpy; Debian's own Python is "externally managed", PEP 668), runs
  OBSTAB_EXTENSION=<extension> pip install --no-build-isolation --no-index --no-deps <copy>
in it and imports obstab from outside any source tree: the installed package, its version and
one computation. The source tree is left untouched (pip builds in the copy).
"""

import os
import shutil
import subprocess
import sys
import tempfile
import venv
from pathlib import Path


def main():
    source, extension = Path(sys.argv[1]).resolve(), Path(sys.argv[2]).resolve()
    with tempfile.TemporaryDirectory(prefix="obstab-pip-") as tmp:
        tmp = Path(tmp)
        copy = tmp / "src" / "python"
        shutil.copytree(source, copy, ignore=shutil.ignore_patterns("tests", "__pycache__", "build", "*.egg-info"))
        shutil.copyfile(source.parent / "CMakeLists.txt", copy.parent / "CMakeLists.txt")
        env_dir = tmp / "venv"
        venv.EnvBuilder(system_site_packages=True, with_pip=False).create(env_dir)
        python = env_dir / "bin" / "python"
        env = dict(os.environ, OBSTAB_EXTENSION=str(extension), PIP_NO_INDEX="1",
                   PIP_DISABLE_PIP_VERSION_CHECK="1", PYTHONDONTWRITEBYTECODE="1")
        env.pop("PYTHONPATH", None)
        # the system's pip, running in the environment's interpreter (a venv without its own pip)
        r = subprocess.run([str(python), "-m", "pip", "install", "--no-build-isolation", "--no-deps", "-q",
                            str(copy)], env=env, cwd=tmp, capture_output=True, text=True)
        if r.returncode != 0:
            sys.exit(f"pip install failed ({r.returncode}):\n{r.stdout}\n{r.stderr}")
        check = ("import obstab, numpy as np; "
                 "c = obstab.Config.defaults(); "
                 "loc = obstab.pmsm.poles(c, points=5); "
                 "assert loc.poles.shape == (5, 5) and loc.poles.dtype == np.complex128; "
                 "print(obstab.__file__); print(obstab.__version__)")
        r = subprocess.run([str(python), "-c", check], env=env, cwd=tmp, capture_output=True, text=True)
        if r.returncode != 0:
            sys.exit(f"import of the installed package failed:\n{r.stdout}\n{r.stderr}")
        where, version = r.stdout.split()
        if not where.startswith(str(env_dir)):
            sys.exit(f"imported obstab from {where}, not from the environment {env_dir}")
        print(f"pip install --no-build-isolation: obstab {version} installed in a virtual environment "
              f"({where})")


if __name__ == "__main__":
    main()
