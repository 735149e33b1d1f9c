# delfly_avoid: the two commands are `make demo` and `make test`; both run `make setup` first.
SHELL := /bin/bash
PYTHON ?= python3
VENV := .venv
STAMP := $(VENV)/.delfly_avoid_setup
# Where a ROS 2 Jazzy install is sourced, use its rclpy instead of the PyPI wheels.
ifeq ($(ROS_DISTRO),jazzy)
VENV_FLAGS := --system-site-packages
ROS_REQS :=
else
VENV_FLAGS :=
ROS_REQS := -r .ci/requirements-ros.txt
endif
# Every process started from here stays on loopback, in a domain of its own unless one is given.
export ROS_AUTOMATIC_DISCOVERY_RANGE := LOCALHOST
# Domain ids 1-101 only: the DDS ports of higher ids fall into Linux's ephemeral port range.
RUN_DOMAIN := $(shell echo $$(( ($$$$ % 101) + 1 )))
ENV := source $(VENV)/bin/activate && source install/setup.bash \
       && export ROS_DOMAIN_ID=$${ROS_DOMAIN_ID:-$(RUN_DOMAIN)}
SOURCES := $(shell find delfly_avoid config -type f -not -name '*.pyc') setup.py setup.cfg package.xml

# `make test PYTEST_ARGS=test/test_control.py` runs that file only; options alone keep `test`.
TEST_PATHS := $(if $(filter test test/% ./test ./test/%,$(PYTEST_ARGS)),,test)

.PHONY: setup build test test-repeat demo bench faults clean distclean

setup: $(STAMP) install/.built

$(STAMP): .ci/requirements.txt .ci/requirements-ros.txt
	$(PYTHON) -m venv $(VENV_FLAGS) $(VENV)
	touch $(VENV)/COLCON_IGNORE
	$(VENV)/bin/python -m pip install -q --upgrade pip
	$(VENV)/bin/python -m pip install -q -r .ci/requirements.txt $(ROS_REQS)
	@# the ROS wheels' message packages are found through the ament index of the venv prefix
	grep -q delfly_avoid-ament $(VENV)/bin/activate || echo 'export AMENT_PREFIX_PATH="$$VIRTUAL_ENV$${AMENT_PREFIX_PATH:+:$$AMENT_PREFIX_PATH}"  # delfly_avoid-ament' >> $(VENV)/bin/activate
	touch $@

install/.built: $(STAMP) $(SOURCES)
	source $(VENV)/bin/activate && colcon build --base-paths . --event-handlers console_cohesion- > build-log.txt 2>&1 \
	  || { cat build-log.txt; exit 1; }
	@source $(VENV)/bin/activate && colcon list --base-paths . | grep -q '(ros.ament_python)' || { echo 'colcon does not see an ament_python package'; exit 1; }
	touch $@

build: setup

# The suite runs in a domain of its own (DELFLY_TEST_DOMAIN_ID pins one) and says which first.
test: setup
	@id=$${DELFLY_TEST_DOMAIN_ID:-$$(( RANDOM % 101 + 1 ))}; \
	echo "delfly_avoid tests: ROS_DOMAIN_ID=$$id, ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST"; \
	$(ENV) && DELFLY_TEST_DOMAIN_ID=$$id python -m pytest $(TEST_PATHS) $(PYTEST_ARGS)

# The full suite N times in a row; LOAD=1 keeps one core busy meanwhile.
test-repeat: setup
	N=$(or $(N),10) LOAD=$(or $(LOAD),0) bash .ci/test-repeat

demo: setup
	$(ENV) && python -m delfly_avoid.tools.demo $(DEMO_ARGS)

bench: setup
	$(ENV) && python -m delfly_avoid.tools.bench.textons && python -m delfly_avoid.tools.bench.optic_flow \
	  && python -m delfly_avoid.tools.bench.latency && python -m delfly_avoid.tools.bench.pipeline \
	  && python -m delfly_avoid.tools.bench.plumbing && python -m delfly_avoid.tools.bench.sim

# The fault suite: every test marked `faults`, with 10000 fuzzed inputs and every
# node killed mid-flight, each printing its figures; `make faults SOAK=600` then soaks the
# simulator and the pipeline for 600 s (RSS, CPU and latency every 30 s).
faults: setup
	@id=$${DELFLY_TEST_DOMAIN_ID:-$$(( RANDOM % 101 + 1 ))}; \
	echo "delfly_avoid faults: ROS_DOMAIN_ID=$$id, ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST"; \
	$(ENV) && DELFLY_TEST_DOMAIN_ID=$$id DELFLY_FAULTS_N=$${DELFLY_FAULTS_N:-10000} \
	  python -m pytest test -m faults -s -p no:cacheprovider --timeout 1800 $(PYTEST_ARGS)
	@if [ -n "$(SOAK)" ]; then $(ENV) && python -m delfly_avoid.tools.bench.pipeline \
	  --duration $(SOAK) --window 30; fi

clean:
	rm -rf build install log build-log.txt

distclean: clean
	rm -rf $(VENV)
