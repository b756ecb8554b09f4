"""Build the Cython kernels and link them to Debian's SUNDIALS (apt: libsundials-dev)."""
import os
import sys

from setuptools import Extension, setup

SUNDIALS_HEADERS = ["/usr/include/cvode/cvode.h", "/usr/include/nvector/nvector_serial.h"]
SUNDIALS_LIBS = ["sundials_cvode", "sundials_nvecserial", "sundials_sunmatrixdense",
                 "sundials_sunlinsoldense"]


def _check_sundials():
    missing = [h for h in SUNDIALS_HEADERS if not os.path.exists(h)]
    if missing:
        sys.stderr.write(
            "\nbearing_cy needs Debian's SUNDIALS headers and libraries, which are missing "
            f"({', '.join(missing)}).\nInstall them with:\n\n"
            "    sudo apt-get update && sudo apt-get install -y libsundials-dev\n\n"
            "or run `bash scripts/install.sh`, which does it for you.\n\n")
        raise SystemExit(1)


def extensions():
    import numpy
    from Cython.Build import cythonize

    common = dict(include_dirs=[numpy.get_include()],
                  extra_compile_args=["-O3", "-fno-math-errno"],
                  define_macros=[("NPY_NO_DEPRECATED_API", "NPY_1_7_API_VERSION")])
    exts = [
        Extension("bearing_cy._model", ["bearing_cy/_model.pyx"], libraries=["m"], **common),
        Extension("solvers._rk4", ["solvers/_rk4.pyx"], libraries=["m"], **common),
        Extension("solvers._arrowhead", ["solvers/_arrowhead.pyx"],
                  libraries=SUNDIALS_LIBS + ["m"], **common),
        Extension("solvers._cvode", ["solvers/_cvode.pyx"], libraries=SUNDIALS_LIBS + ["m"],
                  **common),
    ]
    return cythonize(exts, include_path=["."], language_level=3,
                     compiler_directives={"embedsignature": True, "boundscheck": False,
                                          "wraparound": False, "cdivision": True,
                                          "initializedcheck": False})


needs_build = not any(a in sys.argv for a in ("egg_info", "dist_info", "--name", "--version"))
if needs_build:
    _check_sundials()
setup(ext_modules=extensions() if needs_build else [])
