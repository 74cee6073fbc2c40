# slamnav — make book | make lab | make test | make setup | make bench
PY      ?= python3.11
VENV    := .venv
BIN     := $(VENV)/bin
STAMP   := $(VENV)/.installed

.PHONY: setup test test-fast bench reproduce clean labs grade book book-serve lab

setup: $(STAMP)

# Re-installs only when environment.txt, requirements-test.txt or pyproject.toml changed (idempotent).
# requirements-test.txt (filterpy) goes in with --no-deps: matplotlib is never installed.
$(STAMP): environment.txt requirements-test.txt pyproject.toml
	@test -x $(BIN)/python || $(PY) -m venv $(VENV) || python3 -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -r environment.txt
	$(BIN)/python -m pip install --quiet --no-deps -r requirements-test.txt
	$(BIN)/python -m pip install --quiet --no-deps --no-build-isolation -e .
	@touch $(STAMP)

# The whole suite (CI). test-fast leaves out the tests marked slow (each over ~10 s): the edit loop.
test: setup
	SLAMNAV_PROFILE=quick OMP_NUM_THREADS=1 $(BIN)/python -m pytest -n 2 --dist loadfile tests

test-fast: setup
	SLAMNAV_PROFILE=quick OMP_NUM_THREADS=1 $(BIN)/python -m pytest -n 2 --dist loadfile -m "not slow" tests

# The quick-profile re-run of every experiment: tables under runs/quick/EXPERIMENT/.
reproduce: setup
	$(BIN)/slamnav reproduce all --profile quick --workers 2

# The lab graders' own tests: stubs current, references pass, stubs fail, every seeded bug caught.
labs: setup
	OMP_NUM_THREADS=1 $(BIN)/python -m slamnav.labs.audit --workers 2

# Grade one lab: make grade LAB=01 [FILE=path/to/solution.py]
grade: setup
	@test -n "$(LAB)" || { echo "usage: make grade LAB=NN [FILE=path/to/solution.py]" >&2; exit 2; }
	OMP_NUM_THREADS=1 $(BIN)/slamnav grade $(LAB) $(FILE)

# The Jupyter Book: every notebook executed (SLAMNAV_PROFILE=quick unless set), zero warnings.
BOOK_OUT  ?= _build/book
BOOK_PORT ?= 8000
book: setup
	SLAMNAV_PROFILE=$${SLAMNAV_PROFILE:-quick} OMP_NUM_THREADS=1 $(BIN)/python -m slamnav.book_build --out $(BOOK_OUT)

# Serve the built book on this machine only (127.0.0.1).
book-serve:
	@test -f $(BOOK_OUT)/_build/html/index.html || { echo "no built book in $(BOOK_OUT): run 'make book' first"; exit 2; }
	@echo "serving $(BOOK_OUT)/_build/html on http://127.0.0.1:$(BOOK_PORT)/ (Ctrl-C stops it)"
	$(BIN)/python -m http.server $(BOOK_PORT) --bind 127.0.0.1 --directory $(BOOK_OUT)/_build/html

# JupyterLab on this machine only (127.0.0.1, port LAB_PORT), serving the repository; jupytext
# opens each notebooks/NN_topic.md as a notebook. Jupyter's token authentication stays on: the
# URL it prints carries the token (set your own with JUPYTER_TOKEN=...). --allow-root only as root.
LAB_PORT ?= 8888
lab: setup
	@echo "JupyterLab on http://127.0.0.1:$(LAB_PORT)/lab (this machine only; open the URL with the token printed below; Ctrl-C stops it)"
	$(BIN)/jupyter-lab --no-browser --ip 127.0.0.1 --port $(LAB_PORT) --ServerApp.port_retries=0 \
		--ServerApp.root_dir="$(CURDIR)" $$(test "$$(id -u)" = 0 && echo --allow-root)

bench: setup
	@for f in bench/bench_*.py; do echo "== $$f"; $(BIN)/python $$f || exit 1; done

clean:
	rm -rf $(VENV) build _build *.egg-info
