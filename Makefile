# The two commands a new machine needs: `make demo` and `make test`.
# Each creates .venv, installs marionette with what it needs (Debian's EGL/GL libraries included
# when missing, for the headless preview), and runs.
PY ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: demo test setup system-deps bench clean

$(STAMP): pyproject.toml
	@$(MAKE) --no-print-directory system-deps
	@$(PY) -c 'import ensurepip, venv' 2>/dev/null || { echo "installing python3-venv"; \
	  SUDO=$$( [ "$$(id -u)" = 0 ] || echo sudo ); \
	  $$SUDO apt-get update -qq && DEBIAN_FRONTEND=noninteractive $$SUDO apt-get install -y -qq python3-venv >/dev/null; }
	test -x $(BIN)/python || $(PY) -m venv $(VENV)
	$(BIN)/python -m pip install -q --upgrade pip
	$(BIN)/python -m pip install -q -e '.[dev]'
	touch $(STAMP)

setup: $(STAMP)

# libegl1 + libgl1 (and Mesa's EGL vendor and llvmpipe driver, which a slim image may lack) let moderngl render
# offscreen through EGL on the CPU.
GL_PACKAGES := libegl1 libgl1 libegl-mesa0 libgl1-mesa-dri
system-deps:
	@if ! ldconfig -p | grep -q 'libEGL.so.1' || ! ldconfig -p | grep -q 'libGL.so.1' \
	    || ! ls /usr/share/glvnd/egl_vendor.d/*mesa*.json >/dev/null 2>&1; then \
	  echo "installing $(GL_PACKAGES) (headless rendering)"; \
	  SUDO=$$( [ "$$(id -u)" = 0 ] || echo sudo ); \
	  $$SUDO apt-get update -qq && DEBIAN_FRONTEND=noninteractive $$SUDO apt-get install -y -qq --no-install-recommends $(GL_PACKAGES) >/dev/null; \
	fi

demo: $(STAMP)
	$(BIN)/marionette demo

test: $(STAMP)
	$(BIN)/python -m pytest

bench: $(STAMP)
	for b in benchmarks/*.py; do $(BIN)/python $$b || exit 1; done

clean:
	rm -rf $(VENV) build *.egg-info out
