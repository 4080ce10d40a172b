# bipedplan: `make demo` runs the humanoid demo (walk, turn, push), `make test` the whole suite,
# `make colcon-test` builds a colcon workspace of the checkout and runs `colcon test` in it
# (the lint and packaging tests) and `colcon test-result`. All create .venv and install
# everything on a fresh machine.
PYTHON ?= python3
VENV   ?= .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.bipedplan-installed
export ROS_AUTOMATIC_DISCOVERY_RANGE ?= LOCALHOST

.PHONY: all install demo test colcon-test bench readme-figure readme-gif readme-gif-only clean

all: test

$(STAMP): setup.py setup.cfg package.xml
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install -q --upgrade pip
	$(PY) -m pip install -q -e '.[ros,test,humanoid]'
	touch $@

install: $(STAMP)

# The MuJoCo humanoid in lockstep (deterministic on a loaded machine): to (1.5, 0.5) m,
# turning to face +y, pushed (+0.2, +0.1) m/s on the way; the bag, the plot (measured CoP
# against the planned ZMP), the summary and, where offscreen OpenGL works, a GIF.
DEMO := demo_output
demo: install
	$(VENV)/bin/bringup --robot humanoid --lockstep --goal 1.5,0.5,90 --push 0.2,0.1@3.0 \
	  --duration 9 --bag $(DEMO)/demo_bag --plot $(DEMO)/demo.png --video $(DEMO)/demo.gif \
	  --summary-json $(DEMO)/summary.json

test: install
	$(PY) -m pytest -q --durations=15 test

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

# The README pictures from a fresh demo run: its plot by `bipedplan plot`, and its video as a
# small GIF (360 px, 12.5 frames a second, 64 colours: ~130 KB).
readme-figure: demo
	mkdir -p docs
	$(VENV)/bin/bipedplan plot $(DEMO)/demo_bag --out docs/demo.png
	$(MAKE) --no-print-directory readme-gif-only

readme-gif: demo
	$(MAKE) --no-print-directory readme-gif-only

readme-gif-only:
	@test -f $(DEMO)/demo.gif || { echo "no $(DEMO)/demo.gif: the demo could not render" \
	  "(no offscreen OpenGL?); docs/demo.gif left as it is"; exit 1; }
	$(PY) -m bipedplan_ros.humanoid.video shrink $(DEMO)/demo.gif docs/demo.gif --width 360 \
	  --fps 12.5 --colors 64

clean:
	rm -rf build install log demo_output .pytest_cache
