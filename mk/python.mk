# python.mk — `make python`: the pcanbnn Python package (python/, cffi in ABI mode over build/libpcanbnn.so)
# installed into a virtual environment under the build folder.
#
# Debian marks its Python "externally managed" (PEP 668): pip refuses to install into /usr. The venv is made
# with --system-site-packages, so Debian's python3-cffi and python3-numpy (installed by `make deps`) serve as the
# package's dependencies and nothing is fetched; --no-build-isolation builds with Debian's setuptools (nothing
# is compiled). Use it with $(BUILD)/python-venv/bin/python, or `. $(BUILD)/python-venv/bin/activate`.
# Elsewhere, `pip install ./python` into any environment of your own works the same way.

PYTHON ?= $(if $(wildcard /usr/bin/python3),/usr/bin/python3,python3)
PY_VENV := $(BUILD)/python-venv

.PHONY: python
python: lib
	$(Q)test -x $(PY_VENV)/bin/python || $(PYTHON) -m venv --system-site-packages $(PY_VENV)
	$(Q)PCANBNN_BUILD=$(abspath $(BUILD)) $(PY_VENV)/bin/python -m pip install --quiet --no-build-isolation \
	    --disable-pip-version-check ./python
	$(Q)$(PY_VENV)/bin/python -c 'import pcanbnn; print("python: pcanbnn", pcanbnn.version(), "in $(PY_VENV), library", pcanbnn.LIBRARY)'
