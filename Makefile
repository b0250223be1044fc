# Entry points. Every target sets up what it needs first (scripts/setup.sh; a fast no-op
# when nothing changed), so each is one command on a fresh machine.
#   make demo   the main job: the paper's pick-and-place through simulator, predictor,
#               scenario player and recorder (ROS 2 processes), then evaluated offline
#   make test   the repo-wide test suite (pytest, ROS tests included)
# Extra pytest arguments: make test PYTEST_ARGS="-k margin -x"

SHELL := /bin/bash
.SHELLFLAGS := -eo pipefail -c
ENV := source scripts/env.sh
PYTEST_ARGS ?=
DEMO_ARGS ?=

.PHONY: setup demo test lint lock report quality bench clean distclean

setup:
	bash scripts/setup.sh

demo: setup
	bash scripts/demo.sh $(DEMO_ARGS)

# TIPOVER_REQUIRE_ROS makes tests/conftest.py fail, not skip, the `ros` tests if rclpy or
# the built messages cannot be imported: here they must run.
test: setup
	$(ENV) && TIPOVER_REQUIRE_ROS=1 python -m pytest $(PYTEST_ARGS)

lint: setup
	$(ENV) && python -m pip install --quiet --no-input -r requirements-dev.txt \
		2> >(grep -v "is ignored: it is neither a file nor a directory" >&2)
	$(ENV) && ruff check . && ruff format --check .

# The paper's results and the parameter studies, regenerated into docs/report.
report: setup
	$(ENV) && python -m tipover_predictor.studies.report --out docs/report $(REPORT_ARGS)

# The prediction-quality table (scenario x metric, with model and sensor errors), printed
# and written to $(QUALITY_OUT) (default docs/quality.md).
QUALITY_OUT ?= docs/quality.md
quality: setup
	$(ENV) && python -m tipover_predictor.quality --output $(QUALITY_OUT) $(QUALITY_ARGS)

# Benchmarks print figures and assert nothing; Pinocchio is a benchmark-only dependency.
bench: setup
	$(ENV) && python -m pip install --quiet --no-input -r requirements-bench.txt \
		2> >(grep -v "is ignored: it is neither a file nor a directory" >&2)
	$(ENV) && for b in bench/bench_*.py; do echo "== $$b"; python $$b || exit 1; done

# Re-pin requirements-lock.txt after editing requirements.txt.
lock:
	bash scripts/lock.sh

clean:
	rm -rf ros2_ws/build ros2_ws/install ros2_ws/log

distclean: clean
	rm -rf .venv
