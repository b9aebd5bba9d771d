# Entry points (see README.md): `make reproduce`, `make test`, `make validate`, `make report` and, for
# developers, `make mutation`.
# Both set up everything they need on a fresh Debian machine: a virtual environment from the
# pinned requirements.txt and the Debian packages (LIGGGHTS + OpenMPI; SLURM + munge for the
# cluster test).  Nothing has to be installed by hand.
SHELL    := /bin/bash
VENV     ?= .venv
PY       := $(VENV)/bin/python
CORES    ?= 2
PRESET   ?= paper
APT_PKGS := liggghts openmpi-bin
APT_TEST := slurm-wlm munge
comma    := ,
space    := $(empty) $(empty)

.PHONY: setup system-deps test-deps reproduce report lint test validate preset-check mutation clean-venv

$(VENV)/.installed: requirements.txt pyproject.toml
	python3 -m venv $(VENV)
	$(VENV)/bin/pip install -q --upgrade pip
	$(VENV)/bin/pip install -q -r requirements.txt
	$(VENV)/bin/pip install -q --no-deps --no-build-isolation -e .
	touch $@

system-deps:
	@bash .ci/apt-install.sh $(APT_PKGS)

test-deps:
	@bash .ci/apt-install.sh $(APT_TEST)

# The compiled dump parser (postproc/readers.py loads it with ctypes; without it the readers use
# pyarrow's CSV reader: same numbers, parsing 3.5x slower in postproc_bench --compare-parsers).
# Temp file + rename: no half-written library.
# The compiled analysis loops (postproc/kernels.py; without them the numpy reference runs: same
# numbers, see tests/test_postproc_kernels.py).  -ffp-contract=off: no fused multiply-adds, so the
# loops round as numpy does on every architecture; -fno-math-errno: sqrt is one instruction
# (errno is never read; results are unchanged).
postproc/%.so: postproc/%.c
	$(CC) -O2 -ffp-contract=off -fno-math-errno -Wall -Wextra -shared -fPIC -o $@.tmp $< -lm
	mv $@.tmp $@

setup: system-deps $(VENV)/.installed postproc/_fastparse.so postproc/_kernels.so

# The whole paper: IFC Figs. 2-3, every simulation and analysis, Fig. 4, results/report.md
# (PRESET=quick -> results/quick/report.md, PRESET=tiny -> results/tiny/report.md).  A killed run
# resumes with the same command (after `$(VENV)/bin/snakemake --unlock` if it was SIGKILLed).
# Each invocation appends a start line and, when snakemake returns, an end line to
# <results_dir>/reproduce_segments.tsv; benchmarks/reproduce_record.py turns them into the run's record.
reproduce: setup
	$(PY) -m rules.scripts.configcheck --preset $(PRESET)
	@seg="$$($(PY) -m rules.scripts.configcheck --preset $(PRESET) --results-dir)/reproduce_segments.tsv"; \
	  mkdir -p "$$(dirname "$$seg")"; \
	  printf 'start\t%s\t%s\n' "$$(date -u +%FT%TZ)" "$(CORES)" >> "$$seg"; \
	  $(VENV)/bin/snakemake --cores $(CORES) --config preset=$(PRESET) --rerun-incomplete --keep-going; rc=$$?; \
	  printf 'end\t%s\t%s\t%s\n' "$$(date -u +%FT%TZ)" "$(CORES)" "$$rc" >> "$$seg"; exit $$rc
	$(MAKE) --no-print-directory report PRESET=$(PRESET)
	@echo "reproduce: done -> $$($(PY) -m rules.scripts.configcheck --preset $(PRESET) --results-dir)/report.md"

# Snakemake's self-contained HTML report of a finished `make reproduce` (every registered figure and table with
# its caption from rules/report/, the workflow graph, run times): results/<preset>/report.html.
report: setup
	$(VENV)/bin/snakemake --config preset=$(PRESET) --report \
	  "$$($(PY) -m rules.scripts.configcheck --preset $(PRESET) --results-dir)/report.html"

# The tree is clean under the linter and both formatters (configuration in pyproject.toml), and the
# workflow under Snakemake's own linter.  `ruff format . && ruff check --fix . && snakefmt Snakefile rules`
# makes the first three so.
lint: $(VENV)/.installed
	$(VENV)/bin/ruff check .
	$(VENV)/bin/ruff format --check .
	$(VENV)/bin/snakefmt --check Snakefile rules
	$(VENV)/bin/snakemake --lint --config preset=tiny

# Lint, then the unit, exact and tiny-engine tests (pytest markers `validate` and `slurm` left out).  One
# process: the tiny workflow test, most of the time, runs its own jobs on both cores (with two pytest-xdist
# workers, at load average ~4, the suite took 732 s against 300-460 s, the workflow test 585 s against 277 s).
test: setup test-deps lint
	$(PY) -m pytest -q -ra -m "not validate and not slurm" tests

# The long checks: the fresh quick-preset reproductions held against stored paper-scale numbers (marker
# `validate`) and the tiny workflow through a one-node SLURM cluster on loopback (marker `slurm`).
# One simulation per test and one rank each: $(CORES) tests side by side, in the two xdist groups the tests
# name (the shear and the cluster test, the two hoppers: ~800 + 150 s and ~400 + 650 s, each test's time in
# a clean serial CI run).
validate: setup test-deps
	$(PY) -m pytest -q -ra -n $(CORES) --dist loadgroup -m "validate or slurm" tests

# Is `quick` inside the noise band of the paper-scale run?  Builds (if needed) the paper-scale and
# quick analyses of CHECK_CASES with LAMMPS, then compares them: results/speed_accuracy/presets.{csv,png}.
CHECK_CASES ?= hopper60 hopper45 hopper30 shaken
preset-check: setup
	$(VENV)/bin/snakemake --cores $(CORES) --config preset=paper --rerun-incomplete \
	  $(foreach c,$(CHECK_CASES),results/analysis/lammps/$(c)/seed1/summary.json)
	$(VENV)/bin/snakemake --cores $(CORES) --config preset=quick --rerun-incomplete \
	  $(foreach c,$(CHECK_CASES),results/quick/analysis/lammps/$(c)/seed1/summary.json)
	$(PY) benchmarks/preset_check.py --cases $(subst $(space),$(comma),$(strip $(CHECK_CASES))) --engines lammps

# Mutation testing (not part of `make test` or CI; ~6000 mutants, many hours on 2 cores: postproc.stats's 287
# took 70 min on a loaded 2-core machine; MUT_MODULES=postproc.stats runs one module): first the hand-written
# one-line mutations of tests/mutation/listed.py, each of which must fail a fast test; then mutmut
# (requirements-dev.txt, installed into $(DEV_TOOLS) without touching the venv; configuration in setup.cfg)
# over the statistics and physics modules, module by module, against the fast tests.  Writes the
# survivors with their diffs to tests/mutation/survivors.txt and the counts to
# benchmarks/results/mutation.json; fails on a survivor that tests/mutation/equivalent.txt does not explain.
DEV_TOOLS     ?= .dev-tools
MUT_MODULES   ?= postproc.stats postproc.cdfs postproc.chains postproc.angles postproc.stress postproc.pipeline postproc.readers ifc.model
MUT_CHILDREN  ?= $(CORES)
# absolute paths: the tests run inside mutants/ and start subprocesses there; an unlisted skip must not
# count as a killed mutant (SKIP_POLICY=warn)
MUT_ENV       := PYTHONPATH=$(abspath $(DEV_TOOLS)) SKIP_POLICY=warn \
                 POSTPROC_PEER_DIR=$${POSTPROC_PEER_DIR:-$(abspath ..)/shared/peer/force-chain-finder}

$(DEV_TOOLS)/.installed: requirements-dev.txt $(VENV)/.installed
	$(VENV)/bin/pip install -q --no-deps --target $(DEV_TOOLS) -r requirements-dev.txt
	touch $@

mutation: $(VENV)/.installed postproc/_fastparse.so postproc/_kernels.so $(DEV_TOOLS)/.installed
	nice -n 19 $(PY) tests/mutation/listed.py --out tests/mutation/listed.json
	rm -rf mutants mutation-logs && mkdir mutation-logs
	for m in $(MUT_MODULES); do \
	  $(MUT_ENV) nice -n 19 $(PY) -m mutmut run --max-children $(MUT_CHILDREN) "$$m.*" > mutation-logs/$$m.log 2>&1 \
	    || { tail -50 mutation-logs/$$m.log; exit 1; }; \
	done
	$(MUT_ENV) $(PY) tests/mutation/report.py --listed tests/mutation/listed.json \
	  --out benchmarks/results/mutation.json --survivors tests/mutation/survivors.txt \
	  --results-out tests/mutation/results.txt --logs $(foreach m,$(MUT_MODULES),mutation-logs/$(m).log)

clean-venv:
	rm -rf $(VENV)
