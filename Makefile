# Two entry points (see README): `make demo` (main job) and `make test`; `make test-fast` for quick checks.
VENV ?= .venv
BIN := $(VENV)/bin
OUT ?= out
DEMO_SPP ?= 1024

.PHONY: demo test test-fast lint setup clean

$(VENV)/.ready: pyproject.toml tools/setup.sh tools/node/package-lock.json
	VENV=$(VENV) bash tools/setup.sh
	touch $@

setup: $(VENV)/.ready

# Build the default Snyder (2005) room, path-trace the reference at 512x512,
# rasterize the preview and compare the two per region; write the browser
# viewer as a static site, read its frame back from headless Chromium and
# compare that too.
demo: $(VENV)/.ready
	$(BIN)/scene-ir snyder2005 -o $(OUT)/snyder2005.json
	$(BIN)/scene-ir render $(OUT)/snyder2005.json -o $(OUT)/ref --spp $(DEMO_SPP)
	$(BIN)/scene-ir preview $(OUT)/snyder2005.json -o $(OUT)/prev
	$(BIN)/scene-ir compare $(OUT)/ref.exr $(OUT)/prev.exr --scene $(OUT)/snyder2005.json -o $(OUT)/cmp
	$(BIN)/scene-ir site $(OUT)/snyder2005.json --ref $(OUT)/ref -o $(OUT)/site
	$(BIN)/scene-ir view $(OUT)/snyder2005.json --ref $(OUT)/ref --snapshot $(OUT)/view
	$(BIN)/scene-ir compare $(OUT)/ref.exr $(OUT)/view.exr --scene $(OUT)/snyder2005.json -o $(OUT)/cmp_view

test: $(VENV)/.ready
	$(BIN)/python -m pytest

# Everything but the slow, browser and Dask tests (markers in pyproject.toml): under a minute on 2 cores.
test-fast: $(VENV)/.ready
	$(BIN)/python -m pytest -m "not slow and not browser and not dask"

lint: $(VENV)/.ready
	$(BIN)/ruff check . && $(BIN)/ruff format --check .

clean:
	rm -rf $(OUT) .pytest_cache test-failures
