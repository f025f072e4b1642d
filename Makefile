# armaware_ros: the two commands of the README and the set-up they share.
VENV := .venv
PY := $(VENV)/bin/python
# DDS stays on loopback; each make invocation picks a domain of its own unless one is given.
export ROS_AUTOMATIC_DISCOVERY_RANGE := LOCALHOST
export ROS_DOMAIN_ID ?= $(shell echo $$(( $$$$ % 90 + 10 )))
export MUJOCO_GL ?= osmesa

.PHONY: setup test lint demo clean

setup:
	@tools/setup_env.sh

lint: setup
	$(VENV)/bin/ruff check $(wildcard armaware_ros test bench tools)

test: setup lint
	$(PY) -m pytest test -q -p no:cacheprovider --timeout=600 -W ignore::DeprecationWarning

demo: setup
	$(PY) tools/demo.py

clean:
	rm -rf build install log $(VENV) .cache
