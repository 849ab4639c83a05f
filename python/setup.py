# Builds the package's compiled part with the project's CMake build and puts it into the package, offline.
#   JAMFLOW_CMAKE_BUILD_DIR=DIR   use that configured build tree (make test passes its own): only the module's
#                                 target is built there
#   otherwise                     a build tree of its own, build-python/ at the repository root (Release, the
#                                 portable library, no tests or benchmarks)
# What goes into the package: BUILD/python/jamflow/_jamflow*.so and lib/ (the library copies per x86-64 level,
# found through the module's run path $ORIGIN/lib).
import os
import re
import shutil
import subprocess
from pathlib import Path

from setuptools import Distribution, setup
from setuptools.command.build_py import build_py

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent


def project_version() -> str:
    text = (ROOT / "CMakeLists.txt").read_text()
    return re.search(r"project\(jamflow VERSION ([0-9.]+)", text).group(1)


class BuildWithCMake(build_py):
    def run(self):
        super().run()
        build = Path(os.environ.get("JAMFLOW_CMAKE_BUILD_DIR") or ROOT / "build-python").resolve()
        if not (build / "CMakeCache.txt").exists():
            subprocess.check_call(["cmake", "-S", str(ROOT), "-B", str(build), "-G", "Ninja",
                                   "-DCMAKE_BUILD_TYPE=Release", "-DJAMFLOW_TESTS=OFF", "-DJAMFLOW_BENCH=OFF",
                                   "-DJAMFLOW_PYTHON_PACKAGE=ON"])
        subprocess.check_call(["cmake", "--build", str(build), "--target", "jamflow_python"])
        built = build / "python" / "jamflow"
        modules = list(built.glob("_jamflow*.so"))
        if not modules:
            raise RuntimeError(f"the CMake build in {build} made no _jamflow module (is pybind11-dev installed?)")
        dest = Path(self.build_lib) / "jamflow"
        for m in modules:
            shutil.copy2(m, dest / m.name)
        if (built / "lib").exists():
            shutil.copytree(built / "lib", dest / "lib", dirs_exist_ok=True)


class BinaryDistribution(Distribution):
    def has_ext_modules(self):
        return True


setup(version=project_version(), cmdclass={"build_py": BuildWithCMake}, distclass=BinaryDistribution)
