# fruitpack: `make demo`, `make test`, `make bench` (each sets up what is missing first).
SHELL := /bin/bash
.DEFAULT_GOAL := help
ROOT := $(abspath $(dir $(lastword $(MAKEFILE_LIST))))
# The machine's role (setup/setup.sh): rt, gpu or all (one machine for everything).
ROLE ?= all

.PHONY: help setup setup-test demo test test-faults test-long bench urdf clean

help:
	@echo "make demo   - set up, then run the picking loop in simulation (results/demo/)"
	@echo "make test   - set up, build and run every test (what CI runs)"
	@echo "make bench  - set up, then run the benchmarks (results/bench/bench.json)"
	@echo "make test-faults - every fault scenario (tests/faults), the partition and the soak too"
	@echo "make test-long - the scenarios too long for CI (the full 15-apple episode)"
	@echo "make setup  - only install what is missing and build (ROLE=rt|gpu|all, default all)"
	@echo "make urdf   - regenerate the URDF from the description YAMLs"
	@echo "make clean  - remove the builds (keeps the venv)"

setup:
	@ROLE=$(ROLE) bash $(ROOT)/setup/setup.sh

# The tests cover both machines' code and train small models: they need ROLE=all and the test tools.
setup-test:
	@if [ "$(ROLE)" != all ]; then echo "make test needs ROLE=all (got ROLE=$(ROLE))" >&2; exit 2; fi
	@ROLE=all FRUITPACK_TEST=1 bash $(ROOT)/setup/setup.sh

test: setup-test
	@bash $(ROOT)/tests/run_all.sh

test-faults: setup-test
	@bash $(ROOT)/tests/run_faults.sh

test-long: setup-test
	@bash $(ROOT)/tests/run_long.sh

demo: setup
	@source $(ROOT)/env.sh && fruitpack demo $(if $(GUI),--gui,)

bench:
	@ROLE=all FRUITPACK_BENCH=1 bash $(ROOT)/setup/setup.sh
	@source $(ROOT)/env.sh && fruitpack bench

urdf:
	@source $(ROOT)/env.sh && fruitpack gen-urdf

clean:
	rm -rf $(ROOT)/build $(ROOT)/catkin_ws/build $(ROOT)/catkin_ws/devel $(ROOT)/catkin_ws/logs \
	  $(ROOT)/src_py/fruitpack/_core*.so
