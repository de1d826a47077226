# Two entry points (see README):
#   make run   — build and pack the FMUs, run the paper's scenarios, write out/report/
#   make test  — ruff, cargo fmt --check and clippy -D warnings, then every test: Rust unit +
#                C-ABI integration tests, fmpy checks
# Both install what they need: the Python venv from python-check/requirements.txt, and for
# the tests libclang (scripts/system-deps.sh).

VENV ?= .venv
PY := $(VENV)/bin/python
CARGO ?= cargo

.PHONY: run test pack venv lint bench bench-system fuzz native-check fmi-sim-check clean sizing bench-sizing

pack: venv
	$(CARGO) run --release --locked -p fmu-pack
	PYTHONPATH=python-check $(PY) -m trailersim ssp --out dist/powered_trailer.ssp

# pip prints each package as it goes (the first install takes about a minute on 2 cores)
$(VENV)/.installed: python-check/requirements.txt
	@echo "creating $(VENV) from python-check/requirements.txt (first time: about a minute)"
	python3 -m venv $(VENV)
	$(VENV)/bin/pip install --disable-pip-version-check --progress-bar off -r python-check/requirements.txt
	touch $@

# python-check on the venv's path (a .pth file), so that every command runs from the
# repository root as `.venv/bin/python -m trailersim ...`, without PYTHONPATH
$(VENV)/.path: $(VENV)/.installed
	$(PY) -c "import site, pathlib; pathlib.Path(site.getsitepackages()[0], 'python-check.pth').write_text(str(pathlib.Path('python-check').resolve()) + '\\n')"
	touch $@

venv: $(VENV)/.installed $(VENV)/.path

run: pack venv
	PYTHONPATH=python-check $(PY) -m trailersim report --out out/report
	@echo "report: out/report/index.html"

# ruff over python-check/, its rules in ruff.toml
lint: venv
	$(VENV)/bin/ruff check python-check

test: pack venv lint
	scripts/system-deps.sh
	$(CARGO) fmt --all --check
	$(CARGO) clippy --locked --workspace --all-targets -- -D warnings
	$(CARGO) test --release --locked --workspace
	$(PY) -m pytest python-check

# a sizing study (docs/sizing.md; minutes to hours: not part of run or test); the report's
# sizing section shows out/sizing/*.json. SIZING_ARGS: e.g. --plan full --scheduler tcp://h:8786
SIZING_ARGS ?= --plan standard --lhs-first 16 --maxiter 12
sizing: pack venv
	PYTHONPATH=python-check $(PY) -m trailersim size $(SIZING_ARGS)

# full designs per minute, native vs fmpy master (docs/sizing.md); ≈ 5 min on 2 idle cores
bench-sizing: pack venv
	$(CARGO) build --release --locked -p cosim
	$(PY) python-check/bench_sizing.py $(BENCH_SIZING_ARGS)

fmi-sim-check: pack
	scripts/fmi-sim-check.sh

# The long fuzzing run (tests/fmi_fuzz.rs; `make test` runs 1000 trials per FMU): figures in
# docs/fmi-layer.md. FMI_FUZZ_TRIALS=N for another length.
FMI_FUZZ_TRIALS ?= 50000
fuzz: pack
	FMI_FUZZ_TRIALS=$(FMI_FUZZ_TRIALS) $(CARGO) test --release --locked --test fmi_fuzz -- --nocapture

bench: pack
	$(CARGO) bench --locked --bench fmi_abi

# The native master beside Ecos, libcosim and the fmpy master (docs/native-master.md):
# speed, batch throughput, callgrind instructions per system step. A few minutes.
bench-system: pack
	scripts/system-deps.sh
	$(CARGO) build --release --locked -p cosim
	$(PY) python-check/bench_native.py

# Every scenario x mode x ordering through both masters, bit for bit (long: all drive cycles).
native-check: pack
	scripts/system-deps.sh
	$(CARGO) build --release --locked -p cosim
	PYTHONPATH=python-check $(PY) python-check/native_check.py

clean:
	rm -rf dist $(VENV)
