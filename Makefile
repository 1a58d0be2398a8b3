# The README's two commands: `make demo` (the main job) and `make test` (the whole suite).
# Each creates .venv on first use, so a fresh machine needs only python3 and make.
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed

.PHONY: demo test test-fast lint bench stages clean bpy node

$(BIN)/python:
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip

$(STAMP): pyproject.toml | $(BIN)/python
	$(BIN)/python -m pip install --quiet -e '.[usd,dev,chart,farm,bench]'
	touch $(STAMP)

# Blender Cycles as a real renderer in the tests: bpy 5.0.1 is Blender as a Python module for
# Python 3.11 and pins numpy<2, so it gets a venv of its own and runs as a subprocess
BPY_PYTHON ?= $(shell command -v python3.11 || command -v python3)
BPY_VENV   := .venv-bpy
BPY_STAMP  := $(BPY_VENV)/.installed

$(BPY_STAMP):
	$(BPY_PYTHON) -m venv $(BPY_VENV)
	$(BPY_VENV)/bin/python -m pip install --quiet --upgrade pip
	$(BPY_VENV)/bin/python -m pip install --quiet bpy==5.0.1 'numpy<2'
	$(BPY_VENV)/bin/python -c "import bpy; assert bpy.app.version_string == '5.0.1'"
	touch $(BPY_STAMP)

bpy: $(BPY_STAMP)

# three.js' IESLoader under node, a real-time engine's IES reader in the consumer tests: the
# pinned version of tests/node/package-lock.json, installed into tests/node/node_modules
NODE_DIR   := tests/node
NODE_STAMP := $(NODE_DIR)/node_modules/.installed

$(NODE_STAMP): $(NODE_DIR)/package.json $(NODE_DIR)/package-lock.json
	cd $(NODE_DIR) && npm ci --no-audit --no-fund --silent
	touch $(NODE_STAMP)

node: $(NODE_STAMP)

STAGES := gallery street office

# The main job: process the example stages, validate what was written, render each stage from
# its baked results beside the full-profile reference (with the difference and a lux map),
# and draw every example profile.
demo: $(STAMP)
	rm -rf demo-output
	mkdir -p demo-output/renders demo-output/profiles
	$(BIN)/usdies inspect --json stages/profiles/* > demo-output/profiles/inspect.json
	$(BIN)/usdies process $(STAGES:%=stages/%.usda) -o demo-output -q \
		--report demo-output/report.json
	$(BIN)/usdies validate $(STAGES:%=demo-output/%.usda) > demo-output/validate.txt
	tail -n 3 demo-output/validate.txt
	for s in $(STAGES); do \
		$(BIN)/usdies render stage demo-output/$$s.usda -o demo-output/renders/$$s.png \
			--compare --illuminance || exit 1; \
	done
	for p in stages/profiles/*.ies stages/profiles/*.ldt; do \
		$(BIN)/usdies render profile $$p -o demo-output/profiles/$$(basename $$p).png || exit 1; \
	done
	@echo "demo-output/: processed stages, renders/ and profiles/"

lint: $(STAMP)
	$(BIN)/ruff check usdies tests benchmarks stages
	$(BIN)/mypy usdies

test: lint $(BPY_STAMP) $(NODE_STAMP)
	$(BIN)/python -m pytest -q

# the inner loop: no real renderers or external programs, nothing slow (see tests/conftest.py)
test-fast: $(STAMP)
	$(BIN)/python -m pytest -q -m "not (bpy or node or radiance or gl or openjd or slow)"

bench: $(STAMP)
	$(BIN)/python benchmarks/parse.py
	$(BIN)/python benchmarks/accuracy_vs_speed.py
	$(BIN)/python benchmarks/stage.py
	$(BIN)/python benchmarks/fuzz.py
	$(BIN)/python benchmarks/fuzz_usd.py

# rewrite the example profiles and stages (both are committed)
stages: $(STAMP)
	$(BIN)/python stages/generate_profiles.py
	$(BIN)/python stages/generate_stages.py

clean:
	rm -rf $(VENV) $(BPY_VENV) $(NODE_DIR)/node_modules demo-output
