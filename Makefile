# labkit: `make lab` for students and lecturers, `make test` for everyone.
# Both create and fill .venv on first use (Python 3.11+ and make are all a machine needs).

PYTHON ?= $(shell command -v python3.11 || command -v python3)
VENV   := .venv
PY     := $(VENV)/bin/python
# Two set-ups: what the lab needs (labkit and JupyterLab: `make lab`), and that plus the
# developer tools (pytest, nbval, ruff, playwright...: `make test` and the instructor targets).
LAB_STAMP := $(VENV)/.lab-installed
STAMP     := $(VENV)/.dev-installed
JOBS   ?= 2
LAB_ARGS ?=
# Jupyter refuses to run as root unless told; containers and CI machines often are root.
ALLOW_ROOT := $(shell [ "$$(id -u)" = 0 ] && echo --allow-root)

.PHONY: help setup setup-lab lab lecture test test-fast lint format bench logs fixtures solve release grade clean

help:
	@echo "make lab     set up .venv and start JupyterLab on notebooks/"
	@echo "make test    set up .venv and run the whole test suite (code, doctests, notebooks, lint)"
	@echo "make bench   run the benchmarks, write benchmarks/results.json"
	@echo "make logs    regenerate every recorded run in labkit/data/logs/"
	@echo "make fixtures regenerate the self-checks' expected values (labkit/data/fixtures/*.derived.json)"
	@echo "make lint    ruff check, format check and mypy (labkit, autograder)"
	@echo "make lecture solved notebooks (reference filled in) in JupyterLab, for lecture"
	@echo "make solve   write solved notebooks (reference solutions filled in) to build/solved/"
	@echo "make grade   grade the example class (data/example_class) into build/grades/ (FEEDBACK=full)"
	@echo "make release build the student release in dist/student/ (no solutions, no grader)"

$(LAB_STAMP): pyproject.toml
	@test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet -e '.[lab]'
	@touch $(LAB_STAMP)

$(STAMP): pyproject.toml
	@test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet -e '.[dev,lab]'
	@touch $(LAB_STAMP) $(STAMP)

setup-lab: $(LAB_STAMP)

setup: $(STAMP)

lab: $(LAB_STAMP)
	$(VENV)/bin/jupyter lab $(ALLOW_ROOT) $(LAB_ARGS) notebooks/

lecture: solve
	$(VENV)/bin/jupyter lab $(ALLOW_ROOT) $(LAB_ARGS) build/solved/

test: $(STAMP) lint solve
	MPLBACKEND=Agg $(PY) -m pytest -n $(JOBS) tests labkit solutions
	MPLBACKEND=Agg $(PY) -m pytest -n $(JOBS) --dist loadfile --nbval-lax --nbval-current-env \
		--nbval-cell-timeout=300 notebooks build/solved

test-fast: $(STAMP)
	MPLBACKEND=Agg $(PY) -m pytest -n $(JOBS) -x tests labkit solutions

lint: $(STAMP)
	$(VENV)/bin/ruff check .
	$(VENV)/bin/ruff format --check .
	$(VENV)/bin/mypy

format: $(STAMP)
	$(VENV)/bin/ruff format .
	$(VENV)/bin/ruff check --fix .

bench: $(STAMP)
	MPLBACKEND=Agg $(PY) -m benchmarks

logs: $(STAMP)
	$(PY) -m labkit.world.make_logs

fixtures: $(STAMP)
	$(PY) -m autograder.fixture_builders

solve: $(STAMP)
	$(PY) -m autograder.solve --out build/solved

# The example class (data/example_class/, python -m autograder.example_class) graded as an
# instructor would; short call and cell limits so that its endless loop costs seconds, not minutes
# (the slowest cell of the solved notebooks takes under 4 s here: 10 s leaves room for a busy
# machine; the CLI's own defaults are 30 s a call and 120 s a cell).
# A rerun resumes: only changed submissions are graded again.
GRADE_OUT ?= build/grades
# What students are told about a failed test: reasons (the default: never a hidden input or
# a message) or full (the message too); the records keep everything either way.
FEEDBACK ?= reasons
grade: $(STAMP)
	$(VENV)/bin/labkit-grade data/example_class --out $(GRADE_OUT) --jobs $(JOBS) \
		--call-timeout 5 --cell-timeout 10 --feedback $(FEEDBACK)
	@echo
	@echo "class:     $(GRADE_OUT)/summary.html (plots, misconceptions; summary.md in words)"
	@echo "gradebook: $(GRADE_OUT)/grades.csv (one row per student; private, like each record.json)"
	@echo "feedback:  $(GRADE_OUT)/students/<student>/feedback.html (and .md, results.json)"
	@echo "           e.g. $(GRADE_OUT)/students/student_08/feedback.md"

release: $(STAMP)
	$(PY) -m autograder.release --out dist/student

clean:
	rm -rf $(VENV) build dist *.egg-info .pytest_cache .ruff_cache
