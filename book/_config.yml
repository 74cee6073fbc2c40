# Jupyter Book 1 configuration. Build from the repository root:
#   jupyter-book build . --config book/_config.yml --toc book/_toc.yml -W -n --keep-going --path-output _build/book
# (`make book` does this). Every notebook is executed at every build, offline.
title: "slamnav: RL and SLAM for mobile-robot navigation"
author: "the slamnav contributors"
copyright: "2026"
only_build_toc_files: true
exclude_patterns:
  - .venv/*
  - _build/*
  - "**/_build/*"
  - runs/*
  - results/*
  - labs/_solutions/*
  - labs/_mutants/*
  - labs/*/README.md
  - "**/.ipynb_checkpoints/*"
  - README.md
  - docs/*
  - bench/*
  - tests/*
  - slamnav/*
  - .ci/*
  - .pytest_cache/*
  - "**/.pytest_cache/*"
  - "**/__pycache__/*"
  - .git/*

execute:
  execute_notebooks: force      # `cache` keys on cell source only and would ignore SLAMNAV_PROFILE
  timeout: 120                  # seconds per cell; the whole notebook's budget (60 s) is a test
  allow_errors: false
  stderr_output: show
  exclude_patterns: []

bibtex_bibfiles:
  - book/references.bib

launch_buttons:
  notebook_interface: ""
  binderhub_url: ""
  jupyterhub_url: ""
  colab_url: ""
  thebe: false

repository:
  url: ""

html:
  use_download_button: false     # else the removed cells' code is downloadable
  use_repository_button: false
  use_issues_button: false
  use_edit_page_button: false
  use_multitoc_numbering: true
  home_page_in_navbar: true
  extra_footer: "Built offline from the repository; every figure is drawn by code that ran during this build."

latex:
  latex_documents:
    targetname: book.tex

parse:
  myst_enable_extensions:
    - amsmath
    - dollarmath
    - colon_fence
    - deflist
    - substitution

sphinx:
  recursive_update: true
  local_extensions:
    slamnav_book: _ext            # relative to this file
  extra_extensions:
    - sphinx-mathjax-offline      # the package imports under this (hyphenated) name
    - sphinx_exercise             # {exercise} / {solution} (solutions as closed dropdowns)
    - sphinx_proof                # {prf:algorithm} boxes
  config:
    html_copy_source: false       # else `remove-cell` code is published under _sources/
    html_show_sourcelink: false
    nb_execution_raise_on_error: true
    nb_execution_show_tb: true
    bibtex_reference_style: author_year
    proof_title_format: " %t"    # boxes are titled "Algorithm 10 (Value iteration)": the thesis's number, or none
    html_theme_options:
      use_download_button: false
      launch_buttons: {}
      show_toc_level: 2
