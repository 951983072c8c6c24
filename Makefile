# scourwatch — every target sets itself up on a fresh machine (Python 3.11, pip, gcc).
PYTHON ?= $(shell command -v python3.11 || command -v python3)
VENV   ?= .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.installed-$(shell cat pyproject.toml | cksum | cut -d' ' -f1)

# DDS must never leave this host (DEVELOPERS.md network rule).
export ROS_AUTOMATIC_DISCOVERY_RANGE ?= LOCALHOST
export ROS_DOMAIN_ID ?= 42
export MPLBACKEND ?= Agg

.PHONY: install test test-net test-load test-colcon test-field test-traffic test-startup test-startup-plain demo lint bench design bridge-trial study soak soak-sweep sample-bag clean

install: $(STAMP)
	@$(PY) -m scour_ros.build_interfaces
	@$(PY) -c "from scour_sim_node.vbi import warm_up; warm_up()"

$(STAMP): pyproject.toml
	@test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -e '.[test,ros,study,cluster,import]'
	@rm -f $(VENV)/.installed-*
	@touch $@

# --durations: the slowest tests named in every run's log, to see where make test's time goes.
test: install
	$(PY) -m pytest -q --durations=30

# Issue 7's multi-host tests: network namespaces joined by an impairing relay (root, /dev/net/tun).
test-net: install
	$(PY) -m pytest -q -rs -m net tests/graph/test_net.py

# Issue 18's load test: 60 passes with the sim asked for 1000× real time, nothing lost (≈ 1.5 min).
test-load: install
	$(PY) -m pytest -q -m load tests/graph/test_load.py

# Issue 16: the repository as a colcon workspace (scour_msgs + scourwatch_ros), nodes run from install/.
test-traffic: install
	$(PY) -m pytest -q -m traffic tests/graph/test_traffic_graph.py

# Start-up without races: the graph started 30 times plainly (≈ 8.5 min) and 20 times --secure
# (≈ 10.5 min, where a Fast DDS TCP pair that never matches is mended by a new participant on a new
# port: tests/graph/test_startup.py); .ci/run runs both. test-startup-plain: the plain 30 alone.
test-startup: install
	$(PY) -m pytest -q -m startup tests/graph/test_startup.py
test-startup-plain: install
	$(PY) -m pytest -q -m "startup and not startup_secure" tests/graph/test_startup.py

# Field data in: each importer (CSV, miniSEED, UFF 58, TDMS) at 1 kHz and 200 Hz, located through the graph.
test-field: install
	$(PY) -m pytest -q -m field tests/graph/test_locate_graph.py

test-colcon: install
	$(PY) -m pytest -q -m colcon tests/graph/test_colcon.py

lint: install
	$(VENV)/bin/ruff check .
	$(VENV)/bin/ruff format --check .
	$(VENV)/bin/mypy bridge_model scour_sim_node sensor_nodes locator_node msgs_schema scour_ros scourwatch bench tools

demo: install
	$(VENV)/bin/scourwatch modes --plot out/plots
	$(VENV)/bin/scourwatch run --scenario scenarios/default.yaml --params config/params.yaml \
		--alerts-json out/alerts.json --log-dir out/logs --bag bags/demo_$$(date +%Y%m%d_%H%M%S)

# Sensor positions proposed for the shipped bridges at a good MEMS accelerometer's noise (ADXL355
# class, 25 µg/√Hz): docs/design/*.json, rendered into docs/bridges.md by python -m tools.docs.
DESIGN_SEED ?= 2801
design: install
	mkdir -p docs/design
	for b in paper three_span single_span; do \
		$(VENV)/bin/scourwatch design --bridge bridges/$$b.yaml --noise-density 25 --seed $(DESIGN_SEED) \
			--seed-role report --json > docs/design/$$b.json || exit 1; done
	$(PY) -m tools.docs

# The any-bridge locator on the shipped three-span in the pure cores (tools/bridge_trial.py): the
# design's sensors written into bridges/three_span_instrumented.yaml, then healthy and scoured passes.
TRIAL_SEED ?= 2804
bridge-trial: install
	$(VENV)/bin/scourwatch design --bridge bridges/three_span.yaml --noise-density 25 --seed $(DESIGN_SEED) \
		--write bridges/three_span_instrumented.yaml
	$(PY) -m tools.bridge_trial --bridge bridges/three_span_instrumented.yaml --noise-density 1 \
		--baseline 10 --passes 5 --directions left_to_right,right_to_left --seed $(TRIAL_SEED) --seed-role report --json docs/bridges/three_span_trial.json

bench: install
	$(PY) -m pip install --quiet -e '.[bench]'
	$(PY) bench/run.py --out docs/bench/results.json

# The randomised study (the field is not the model): 10 bridges drawn, 10 baseline passes each,
# 1000 test passes, continuous depths (13 min on 2 cores); `make study PASSES=20` is a smoke run.
# Every run is entered in the seed ledger docs/seeds.json (SEED_ROLE: test unless said; the report's
# header says from the ledger whether its seed was fresh). COMPARE: other studies' directories, so
# that the pencil/FFT/SSI comparisons are judged over several seeds. docs/study/ was made with
#   make study-compare-seeds && make study SEED_ROLE=report COMPARE="out/study-5101 out/study-5103"
# (location_log10_odds and depth_sigma_scale were chosen on the tuning seed 5101).
PASSES  ?= 1000
SEED    ?= 5102
SEED_ROLE ?= test
BRIDGES ?= 10
COMPARE ?=
study: install
	$(VENV)/bin/scourwatch study --truth random --bridges $(BRIDGES) --baseline-passes 10 \
		--passes $(PASSES) --seed $(SEED) --seed-role $(SEED_ROLE) --out out/study \
		$(if $(COMPARE),--compare-with $(COMPARE))
# The comparison seeds: 5101 (the tuning seed, 1000 passes) and 5103 (300 passes), ≈ 20 min.
.PHONY: study-compare-seeds
study-compare-seeds: install
	$(VENV)/bin/scourwatch study --truth random --bridges 10 --baseline-passes 10 --passes 1000 \
		--seed 5101 --seed-role tuning --no-fig13 --out out/study-5101
	$(VENV)/bin/scourwatch study --truth random --bridges 10 --baseline-passes 10 --passes 300 \
		--seed 5103 --seed-role report --no-fig13 --out out/study-5103

# Issue 13: which accelerometer a bridge needs — the same 200 test passes (+ 10 baseline) at each
# noise density on all four channels, windows from the deck-end axle detector (study-sensors) or
# from the accelerometers' own departures (study-sensors-accel). docs/study/sensors* were generated
# on SENSOR_SEED 2027, a fresh seed (3: a smoke run while building it); ≈ 45 min on 2 cores.
SENSOR_SEED ?= 2027
DENSITIES ?= 0.1 1 10 25 100
SENSOR_PASSES ?= 200
.PHONY: study-sensors study-sensors-accel
study-sensors: install
	$(VENV)/bin/scourwatch study --noise-density $(DENSITIES) --departures axle --passes $(SENSOR_PASSES) \
		--baseline-passes 10 --seed $(SENSOR_SEED) --seed-role $(SEED_ROLE) --no-ssi --no-fig13 --out out/study-sensors
study-sensors-accel: install
	$(VENV)/bin/scourwatch study --noise-density $(DENSITIES) --departures accelerometers \
		--passes $(SENSOR_PASSES) --baseline-passes 10 --seed $(SENSOR_SEED) --seed-role $(SEED_ROLE) --no-ssi \
		--no-fig13 --out out/study-sensors-accel

# Issue 14: a year on site. `campaigns`: 3 healthy years on each site (365 d × 8 windows) and 60
# scour events (lhs/pier/rhs × summer/winter × 10 seeds) → docs/campaign/report.md (resumable: the
# runs are kept in out/campaigns). `campaign-example`: one continental year with its plots.
# Issue 15: arrivals, departures and windows read from a stream's own signals (2 h at 300 vehicles/h
# at 1, 10 and 25 µg/√Hz; windows per hour at 30–600 vehicles/h) → docs/traffic/report.md.
.PHONY: study-traffic
study-traffic: install
	$(PY) -m scourwatch traffic --out docs/traffic --densities 1 10 25

.PHONY: campaigns campaign-example
campaigns: install
	$(PY) -m scourwatch campaigns --out docs/campaign --runs out/campaigns
campaign-example: install
	$(VENV)/bin/scourwatch campaign --site sites/continental.yaml --days 365 --start-day-of-year 120 --windows-per-day 4 \
		--seed 211 --out docs/campaign/example

# Issue 7's fault soak: 20 passes of a healthy bridge with seeded random sensor faults, checked.
SOAK_SEED ?= 1
soak: install
	rm -rf out/soak
	$(VENV)/bin/scourwatch soak --passes 20 --seed $(SOAK_SEED) --out out/soak

# Issue 18: many seeded soaks, a summary table (docs/soak/ holds the committed one); SCOUR=1 adds
# scour half-way through every soak (support by seed, 0.5–2 m) and checks it is located in time.
SEEDS ?= 1-50
soak-sweep: install
	rm -rf out/soak-sweep$(if $(SCOUR),-scour)
	$(VENV)/bin/scourwatch soak --seeds $(SEEDS) --passes 20 $(if $(SCOUR),--scour) --out out/soak-sweep$(if $(SCOUR),-scour)

sample-bag: install
	rm -rf bags/sample
	$(VENV)/bin/scourwatch run --scenario bags/sample_scenario.yaml --params bags/sample_params.yaml \
		--bag bags/sample --log-dir out/logs-sample
	$(VENV)/bin/scourwatch bag info bags/sample

clean:
	rm -rf $(VENV) out build *.egg-info .pytest_cache .mypy_cache .ruff_cache
