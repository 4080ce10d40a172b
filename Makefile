# bipedplan: `make demo` runs the push-recovery demo, `make test` the whole suite,
# `make colcon-test` builds a colcon workspace of the checkout and runs `colcon test` in it
# (the lint and packaging tests) and `colcon test-result`. All create .venv and install
# everything on a fresh machine.
PYTHON ?= python3
VENV   ?= .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.bipedplan-installed
export ROS_AUTOMATIC_DISCOVERY_RANGE ?= LOCALHOST

.PHONY: all install demo test colcon-test bench readme-figure clean

all: test

$(STAMP): setup.py setup.cfg package.xml
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install -q --upgrade pip
	$(PY) -m pip install -q -e '.[ros,test,humanoid]'
	touch $@

install: $(STAMP)

demo: install
	$(VENV)/bin/bringup --bag demo_output/demo_bag --plot demo_output/demo.png

test: install
	$(PY) -m pytest -q test

# The package as a ROS user builds it: the tracked files in $(WS)/src, the venv's colcon.
WS := build/colcon_ws
COLCON_TESTS := test/test_flake8.py test/test_pep257.py test/test_packaging.py
colcon-test: install
	rm -rf $(WS) && mkdir -p $(WS)/src/bipedplan
	git ls-files -z | xargs -0 cp --parents -t $(WS)/src/bipedplan
	cd $(WS) && export PATH="$(CURDIR)/$(VENV)/bin:$$PATH" && unset AMENT_PREFIX_PATH && \
	  colcon build --event-handlers console_direct- && \
	  colcon test --event-handlers console_direct- --pytest-args $(COLCON_TESTS) && \
	  colcon test-result --verbose

bench: install
	$(PY) -m pip install -q -e '.[bench]'
	$(VENV)/bin/bipedplan bench

# The README picture: a fresh demo run, drawn by `bipedplan plot`.
readme-figure: demo
	mkdir -p docs
	$(VENV)/bin/bipedplan plot demo_output/demo_bag --out docs/demo.png

clean:
	rm -rf build install log demo_output .pytest_cache
