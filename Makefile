# igtbench: set-up, tests and experiments. `make test` and `make reproduce-paper`
# create .venv on first use.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

PHONY_ROBOTS := panda-robot
.PHONY: $(PHONY_ROBOTS) venv test test-fast lint docs browser tcc golden bench teleop-latency evaluate factorial plant-mismatch reproduce-paper clean

$(STAMP): pyproject.toml
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e ".[dev,distributed]"
	touch $(STAMP)

venv: $(STAMP)

# Two pytest workers (pytest-xdist), a test file each at a time (--dist loadfile: a module's
# fixtures are built once); TEST_WORKERS=0 runs in one process.
TEST_WORKERS ?= 2
test: $(STAMP)
	$(BIN)/python -m pytest -n $(TEST_WORKERS) --dist loadfile

# The quick loop: unit and component tests, without the end-to-end runs marked slow.
test-fast: $(STAMP)
	$(BIN)/python -m pytest -m "not slow" -n $(TEST_WORKERS) --dist loadfile

# ruff (the rules in pyproject.toml's [tool.ruff]) over the package, tests and benchmarks; mypy
# ([tool.mypy]) over the package.
lint: $(STAMP)
	$(BIN)/ruff check igtbench tests benchmarks examples
	$(BIN)/mypy

# The HTML documentation -> build/docs/html/index.html: the pages of docs/ and the API reference
# generated from the docstrings (Sphinx, MyST and autodoc: the optional extra "docs"; docs/conf.py
# lists the modules). Any warning fails the build: a broken link or anchor between the pages, a
# docstring that is not valid reST, a listed module or object that moved.
DOCS_STAMP := $(VENV)/.docs-installed
$(DOCS_STAMP): $(STAMP)
	$(BIN)/python -m pip install --quiet -e ".[docs]"
	touch $(DOCS_STAMP)

docs: $(DOCS_STAMP)
	$(BIN)/python -m sphinx -W --keep-going -q -b html docs build/docs/html
	@echo "wrote build/docs/html/index.html"

# Debian's Chromium and ChromeDriver for the browser tests of igtbench teleop (as root; without
# them those tests skip, unless IGTBENCH_REQUIRE_BROWSER=1, which CI sets).
browser:
	@if command -v chromium >/dev/null && command -v chromedriver >/dev/null; then echo "chromium and chromedriver found"; \
	else apt-get update && apt-get install -y --no-install-recommends chromium chromium-driver; fi

# tcc, the Tiny C Compiler (Debian's package): compiles the step's linearisation in a fraction of
# a second, so the default IGTBENCH_JIT=auto runs it compiled from the first run (below 8 MB of C;
# igtbench/control/jit.py); without it the step is interpreted until gcc's background build lands.
tcc:
	@if command -v tcc >/dev/null; then echo "tcc found"; \
	else apt-get update && apt-get install -y --no-install-recommends tcc; fi

# Rewrites the golden regression file (tests/golden/): only in a commit that changes numbers on
# purpose, saying why.
golden: $(STAMP)
	$(BIN)/python tests/golden_runs.py

# Re-import the shipped Franka Panda (configs/robot/panda.yaml) from example-robot-data's URDF
# (the optional extra "robots", about 130 MB); docs/robots.md walks through it.
ERD = $(shell $(BIN)/python -c "import sysconfig; print(sysconfig.get_paths()['purelib'])")/cmeel.prefix/share/example-robot-data/robots/panda_description
panda-robot: $(STAMP)
	$(BIN)/python -m pip install --quiet -e ".[robots]"
	$(BIN)/igtbench robot import $(ERD)/urdf/panda.urdf --package-dir $(ERD)/../../.. --srdf $(ERD)/srdf/panda.srdf \
	  --freeze panda_finger_joint1=0.02 --home 0,-0.785398,0,-2.35619,0,1.5707,0.785398 --tool-link panda_hand_tcp \
	  --posture-weight 0.01 --tracking-weight 5 --out configs/robot/panda.yaml \
	  --note "The Franka Emika Panda, from example-robot-data 6.0.0's panda_description (upstream: frankaemika/franka_ros," \
	  --note "franka_description), Apache License 2.0: panda.LICENSE beside this file. Regenerate with make panda-robot." \
	  --note "The gripper is held open at 0.02 m (its fingers merged into panda_link7); home is the SRDF's ready pose."

bench: $(STAMP)
	$(BIN)/igtbench bench --out results/bench $(if $(COMPILED),--compiled $(COMPILED),)
	$(BIN)/python benchmarks/bench_distance.py

# Live step latency of igtbench teleop in headless Chromium (a minute of scripted driving) and
# the screenshot of docs/teleop.md -> results/teleop/latency.md, docs/teleop.png.
teleop-latency: $(STAMP)
	$(BIN)/python benchmarks/teleop_latency.py

# SCHEDULER=tcp://HOST:8786 runs evaluate, factorial and reproduce-paper on that Dask cluster
# (docs/performance.md); without it, on local worker processes.
ifneq ($(SCHEDULER),)
RUNNER_FLAGS := --executor dask --scheduler $(SCHEDULER)
else
RUNNER_FLAGS :=
endif

# Both controllers (paper parameters) on 60 fresh movements; resumes an interrupted run and
# only rebuilds the report of a finished one.
EVAL_DIR ?= results/evaluation
evaluate: $(STAMP)
	@if [ -f $(EVAL_DIR)/manifest.json ]; then $(BIN)/igtbench report $(EVAL_DIR); \
	else $(BIN)/igtbench evaluate --out $(EVAL_DIR) $(RUNNER_FLAGS); fi

# QUICK=1: a command's small 'quick' sizes (a smoke run), into a results folder of its own.
ifeq ($(QUICK),1)
QUICK_SUFFIX := -quick
QUICK_FLAG := --quick
endif

# The paired factorial out of sample (experiments/factorial_families.yaml: the five point models
# and the QP-failure policy on 20 scenes drawn from both families, 7,200 runs, about an hour on
# 2 cores) into results/factorial/; QUICK=1 runs its small sizes into results/factorial-quick/.
# Resumes an interrupted run. SCENES=fixed: the design on the paper and clinical scenes
# themselves (experiments/factorial.yaml, 17,600 runs: a cluster's job) into
# results/factorial-fixed/. ROBOT=panda: the Franka Panda in its cabinet
# (experiments/factorial_panda.yaml, 4,000 runs) into results/panda/.
ifeq ($(ROBOT),panda)
FACTORIAL_CONFIG := experiments/factorial_panda.yaml
FACTORIAL_DIR ?= results/panda$(QUICK_SUFFIX)
else ifeq ($(SCENES),fixed)
FACTORIAL_CONFIG := experiments/factorial.yaml
FACTORIAL_DIR ?= results/factorial-fixed$(QUICK_SUFFIX)
else
FACTORIAL_CONFIG := experiments/factorial_families.yaml
FACTORIAL_DIR ?= results/factorial$(QUICK_SUFFIX)
endif
factorial: $(STAMP)
	$(BIN)/igtbench ablate --config $(FACTORIAL_CONFIG) --out $(FACTORIAL_DIR) $(QUICK_FLAG) $(RUNNER_FLAGS)

# Plant mismatch as a factor (lag, delay, encoder noise, a 2 mm pose error x the point model x the
# margin) on the paper scene (experiments/plant_mismatch.yaml, 6,000 runs, about two hours on 2
# cores) into results/plant-mismatch/; SCENES=families: lag and pose error on 10 clinical and 10
# stress scenes (experiments/plant_mismatch_families.yaml, 2,400 runs) into
# results/plant-mismatch-families/. QUICK=1: small sizes, into a -quick folder. Resumes.
ifeq ($(SCENES),families)
PLANT_CONFIG := experiments/plant_mismatch_families.yaml
PLANT_DIR ?= results/plant-mismatch-families$(QUICK_SUFFIX)
else
PLANT_CONFIG := experiments/plant_mismatch.yaml
PLANT_DIR ?= results/plant-mismatch$(QUICK_SUFFIX)
endif
plant-mismatch: $(STAMP)
	$(BIN)/igtbench ablate --config $(PLANT_CONFIG) --out $(PLANT_DIR) $(QUICK_FLAG) $(RUNNER_FLAGS)

# The paper's pipeline (experiments/paper.yaml): tune both controllers, evaluate, Tables II/III,
# Fig. 5 -> results/paper/. QUICK=1 runs it small (a smoke run) into results/paper-quick/.
PAPER_DIR ?= results/paper$(QUICK_SUFFIX)
reproduce-paper: $(STAMP)
	$(BIN)/igtbench reproduce --out $(PAPER_DIR) $(QUICK_FLAG) $(RUNNER_FLAGS)

# Safety-aware tuning against the paper's objective, and both tuned pairs out of sample
# (results/safety/, its README): four tunes with N = 16 (experiments/safety/tuning.yaml), the paper
# objective on the paper scene's 10 movements (seed 1), the safe one on SAFE_SCENES scenes of the
# paper family (scene seed 101) x SAFE_COUNT movements (seed 1); then both pairs on EVAL_SCENES
# held-out scenes (scene seed 202) x EVAL_COUNT movements (seed 2). evaluate refuses a held-out
# scene or movement seed that a tune of the evaluated parameters used.
SAFETY_DIR ?= results/safety
SAFE_SCENES ?= 8
SAFE_COUNT ?= 10
EVAL_SCENES ?= 15
EVAL_COUNT ?= 16
SAFETY_TUNE = $(BIN)/igtbench tune --config experiments/safety/tuning.yaml --metrics-config experiments/safety/metrics.yaml $(RUNNER_FLAGS)
SAFETY_FAMILY = experiments/families/paper.yaml
.PHONY: safety
safety: $(STAMP)
	for c in baseline predictive; do \
	  $(SAFETY_TUNE) --controller $$c --out $(SAFETY_DIR)/tune_$${c}_paper --scenario configs/scenario/paper.yaml \
	    --count 10 --seed 1 --resume && \
	  $(SAFETY_TUNE) --controller $$c --out $(SAFETY_DIR)/tune_$${c}_safe --objective safe --family $(SAFETY_FAMILY) \
	    --scenes $(SAFE_SCENES) --scene-seed 101 --count $(SAFE_COUNT) --seed 1 --resume || exit 1; \
	done
	for o in paper safe; do \
	  $(BIN)/igtbench evaluate --family $(SAFETY_FAMILY) --scenes $(EVAL_SCENES) --scene-seed 202 --count $(EVAL_COUNT) \
	    --seed 2 --baseline-params $(SAFETY_DIR)/tune_baseline_$$o/best.yaml \
	    --predictive-params $(SAFETY_DIR)/tune_predictive_$$o/best.yaml --out $(SAFETY_DIR)/oos_$$o $(RUNNER_FLAGS) || exit 1; \
	done
	$(BIN)/python -m igtbench.experiments.safety_report $(SAFETY_DIR)

clean:
	rm -rf $(VENV) build *.egg-info docs/api
