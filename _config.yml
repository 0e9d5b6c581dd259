# Jupyter Book 1.x configuration: https://jupyterbook.org/en/stable/customize/config.html
title: "Imperfect FPUT arrays"
author: "The fpulib authors"
copyright: "2026"
logo: ""
only_build_toc_files: true
exclude_patterns: [".venv/*", "_build/*", "tests/*", "benchmarks/*", "tools/*", "fpulib/*", "README.md", "**/.ipynb_checkpoints", ".pytest_cache/*", ".git/*", ".ci/*", "_vendor/*"]

execute:
  # Notebooks run at build time; jupyter-cache skips unchanged ones.  The expensive
  # ensembles go through fpulib's own results cache (fpulib/cache.py), shared with nbval.
  execute_notebooks: cache
  # Seconds a cell may run before the build fails, naming the notebook and showing the cell.  The
  # longest cell of a cold build (09, design_grid) is under 136 s on a quiet 2-core machine: 600 s
  # leaves it 4x for a loaded machine.  `make book` waits on the kernel in 1 s slices
  # (tools/nbexec.py), so a missed socket wake-up no longer turns into a stall of this length.
  timeout: 600
  allow_errors: false
  stderr_output: remove-warn

parse:
  myst_enable_extensions:
    - amsmath
    - dollarmath
    - colon_fence
    - deflist

html:
  favicon: book/images/favicon.png
  use_repository_button: true
  use_issues_button: false
  home_page_in_navbar: true

repository:
  url: https://github.com/fpulib/fput-tolerances
  path_to_book: ""
  branch: main

launch_buttons:
  notebook_interface: jupyterlab
  binderhub_url: "https://mybinder.org"
  colab_url: "https://colab.research.google.com"

sphinx:
  local_extensions:
    offline_assets: tools/sphinx_ext/
  recursive_update: true
  config:
    html_context:
      default_mode: light
    # Everything the pages load is served from the book itself (see tools/vendor_assets.py).
    html_extra_path: ["_vendor"]
    mathjax_path: "../mathjax/tex-chtml.js"
    # No CDN widget manager: live ipywidgets need a kernel (Binder/Colab/local); the static
    # sliders of fpulib.viz.static_slider work without one.
    nb_ipywidgets_js: {}
    nb_execution_raise_on_error: true
    # Markdown printed by cells (the verdict tables) is MyST, so tables and $math$ render.
    nb_render_markdown_format: myst
    nb_execution_show_tb: true
    html_show_copyright: false
    suppress_warnings: ["mystnb.unknown_mime_type"]
