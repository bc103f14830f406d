"""Installs the pure-Python package; nothing is compiled (cffi ABI mode opens libpcanbnn.so at import time).

At install time the build folder of the checkout being installed (../build, or $PCANBNN_BUILD) is recorded in
pcanbnn/_install_hint.py, so that an installed package finds the library it was installed next to; the
environment variable PCANBNN_LIBRARY and installed prefixes are searched as well (pcanbnn/_lib.py)."""
import os

from setuptools import setup
from setuptools.command.build_py import build_py


class build_py_with_hint(build_py):
    def run(self):
        super().run()
        here = os.path.dirname(os.path.abspath(__file__))
        build = os.environ.get("PCANBNN_BUILD") or os.path.join(here, "..", "build")
        build = os.path.abspath(build)
        if os.path.isfile(os.path.join(build, "libpcanbnn.so")):
            target = os.path.join(self.build_lib, "pcanbnn", "_install_hint.py")
            with open(target, "w", encoding="utf-8") as f:
                f.write('"""Written at install time: the build folder the package was installed from."""\n')
                f.write("BUILD_DIR = %r\n" % build)


setup(cmdclass={"build_py": build_py_with_hint})
