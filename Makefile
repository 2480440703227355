# SPDX-License-Identifier: GPL-2.0-or-later
# wetshear: the workflow's front door.  `make demo` and `make test` are the two set-up commands.
SHELL := /bin/bash
VENV  := .venv
PY    := $(VENV)/bin/python
STAMP := .stamps
SCENE ?= demo
# MPI ranks of the DEM: auto = the cores this process may use minus the 1-minute load average,
# at least 1 (`wetshear dem run --np auto` prints its choice); NP=2 forces two
NP    ?= auto
export OMPI_ALLOW_RUN_AS_ROOT := 1
export OMPI_ALLOW_RUN_AS_ROOT_CONFIRM := 1
export OMPI_MCA_rmaps_base_oversubscribe := 1
PLUGIN := liggghts_plugin/build/libliquidmigration.so

.PHONY: setup apt venv viz plugin test demo validate bench bench-continuum bench-plugin bench-cg bench-sweep clean

setup: $(STAMP)/apt $(STAMP)/venv plugin

# Debian packages (LIGGGHTS 3.8, Open MPI); idempotent: installs only what is missing.
$(STAMP)/apt: apt-packages.txt
	@mkdir -p $(STAMP)
	@missing=$$(for p in $$(grep -v '^#' apt-packages.txt); do dpkg -s $$p >/dev/null 2>&1 || echo $$p; done); \
	if [ -n "$$missing" ]; then \
	  echo "apt: installing $$missing"; \
	  SUDO=$$( [ "$$(id -u)" = 0 ] || echo sudo ); \
	  $$SUDO apt-get update -qq && DEBIAN_FRONTEND=noninteractive $$SUDO apt-get install -y -qq $$missing; \
	fi
	@v=$$(dpkg-query -W -f='$${Version}' liggghts); case "$$v" in 3.8.0*) ;; *) echo "wetshear needs LIGGGHTS 3.8.0, found $$v"; exit 1;; esac
	@touch $@

$(STAMP)/venv: requirements.txt pyproject.toml
	@mkdir -p $(STAMP)
	@test -x $(PY) || python3 -m venv $(VENV)
	$(PY) -m pip install -q -r requirements.txt
	$(PY) -m pip install -q --no-build-isolation --no-deps -e .
	@touch $@

# Optional pictures (wetshear render, the report's DEM snapshots): OVITO's Python module and
# imageio into .venv (requirements-viz.txt), and the Vulkan loader and Mesa drivers OVITO's
# headless renderer needs.  Measured: about 25 s on a fresh machine, about 600 MB.
VIZ_APT := libvulkan1 mesa-vulkan-drivers
viz: $(STAMP)/viz

$(STAMP)/viz: requirements-viz.txt $(STAMP)/venv
	@missing=$$(for p in $(VIZ_APT); do dpkg -s $$p >/dev/null 2>&1 || echo $$p; done); \
	if [ -n "$$missing" ]; then \
	  echo "apt: installing $$missing"; \
	  SUDO=$$( [ "$$(id -u)" = 0 ] || echo sudo ); \
	  $$SUDO apt-get update -qq && DEBIAN_FRONTEND=noninteractive $$SUDO apt-get install -y -qq $$missing; \
	fi
	$(PY) -m pip install -q -r requirements-viz.txt
	@touch $@

plugin: $(STAMP)/apt
	$(MAKE) -C liggghts_plugin

test: setup viz
	$(PY) -m pytest -q -ra tests

demo: setup viz
	$(MAKE) validate SCENE=demo

# Each benchmark prints its ratios and writes its record (benchmarks/record.py) into BENCH_DIR.
BENCH_DIR ?= $(RUNS_ROOT)/bench
bench: bench-continuum bench-cg bench-plugin bench-sweep

bench-continuum: setup
	$(PY) benchmarks/bench_continuum.py --json $(BENCH_DIR)/continuum.json

bench-cg: setup
	$(PY) benchmarks/bench_cg.py --json $(BENCH_DIR)/cg.json

bench-plugin: setup
	$(PY) benchmarks/bench_plugin.py --json $(BENCH_DIR)/plugin.json

bench-sweep: setup
	$(PY) benchmarks/bench_sweep.py --json $(BENCH_DIR)/sweep.json

clean:
	rm -rf runs liggghts_plugin/build $(STAMP)

# Shipped reference data (validation/SCENE/README.md): `make reference-report` rebuilds the scene's
# report and metrics from it alone (no DEM) into runs/SCENE/report/; `make export-reference`
# exports a finished run (runs/SCENE after `make validate`) into it.
REF_SCENE ?= paper72
.PHONY: reference-report export-reference
reference-report: $(STAMP)/venv
	$(PY) -m workflow.cli reference-report $(REF_SCENE)

export-reference: $(STAMP)/venv
	$(PY) -m workflow.cli export $(or $(WETSHEAR_RUNS),runs)/$(REF_SCENE) validation/$(REF_SCENE) --force

# Plain LIGGGHTS decks of the shipped scenes (dem_inputs/decks/SCENE/: `wetshear dem export`;
# tests/dem/test_export_deck.py checks that they are up to date with the scenes and templates).
DECK_SCENES := $(sort $(basename $(notdir $(wildcard dem_inputs/scenes/*.toml))))
.PHONY: decks
decks: $(STAMP)/venv
	@for s in $(DECK_SCENES); do $(PY) -m workflow.cli dem export $$s --out dem_inputs/decks/$$s --force || exit 1; done

# A one-node SLURM cluster on this machine for the sweep's job array (`wetshear sweep ... --emit-slurm
# DIR`, then `sbatch DIR/sweep.sbatch`): workflow/sweep/slurm_local.sh installs slurm-wlm and munge
# if missing, starts munged, slurmctld and slurmd with their config, state and logs in
# $WETSHEAR_SLURM_DIR (default /tmp/wetshear-slurm) and prints the SLURM_CONF line for the clients;
# `make slurm-stop` stops the daemons it started (tests/workflow/test_slurm_real.py runs its own).
.PHONY: slurm slurm-stop slurm-status
slurm:
	@bash workflow/sweep/slurm_local.sh start

slurm-stop:
	@bash workflow/sweep/slurm_local.sh stop

slurm-status:
	@bash workflow/sweep/slurm_local.sh status

# The scene -> DEM -> CG -> fit -> calibrate -> continuum -> report pipeline (file-dependent targets).
-include workflow/pipeline.mk
