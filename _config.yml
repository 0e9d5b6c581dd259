# Jupyter Book 1.x configuration: https://jupyterbook.org/en/stable/customize/config.html
title: "Imperfect FPUT arrays"
author: "The fpulib authors"
copyright: "2026"
logo: ""
only_build_toc_files: true
exclude_patterns: [".venv/*", "_build/*", "tests/*", "benchmarks/*", "tools/*", "fpulib/*", "README.md", "**/.ipynb_checkpoints", ".pytest_cache/*", ".git/*", ".ci/*", "_vendor/*"]

execute:
  # Notebooks run at build time; jupyter-cache skips unchanged ones.  The expensive
  # ensembles go through fpulib's own results cache (fpulib/ensembles/cache.py), shared with nbval.
  execute_notebooks: cache
  # Seconds a cell may run before the build fails, naming the notebook and showing the cell.  The
  # longest cell of a cold build is 06's ledger (every ensemble its claims read, with the second
  # seed), a few minutes on a quiet 2-core machine, and runs beside another notebook: 1200 s leaves
  # it room on a loaded machine.  `make book` waits on the kernel in 1 s slices
  # (tools/nbexec.py), so a missed socket wake-up no longer turns into a stall of this length.
  timeout: 1200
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
  # Off until the book is published from a real repository: then set `repository.url` below to it
  # and `use_repository_button: true` (the Binder/Colab launch buttons also need `launch_buttons`
  # with `binderhub_url` / `colab_url`).  With them off no page links to a repository.
  use_repository_button: false
  use_issues_button: false
  use_edit_page_button: false
  home_page_in_navbar: true

repository:
  url: ""
  path_to_book: ""
  branch: main

launch_buttons:
  notebook_interface: jupyterlab
  binderhub_url: ""
  colab_url: ""
  thebe: false

# Citations: sphinxcontrib-bibtex (it ships with jupyter-book); the References page is book/references.md.
bibtex_bibfiles:
  - references.bib

sphinx:
  extra_extensions:
    - sphinx.ext.autodoc
    - sphinx.ext.napoleon
  local_extensions:
    offline_assets: tools/sphinx_ext/
  recursive_update: true
  config:
    html_context:
      default_mode: light
    bibtex_default_style: unsrt
    # Numbered figures and tables, referred to with {numref} in the prose.  The chapters are numbered
    # in _toc.yml, so a figure's number is its chapter's and its place in it: "Fig. 4.2".
    numfig: true
    numfig_secnum_depth: 1
    # Everything the pages load is served from the book itself (see tools/vendor_assets.py).
    # _build/live: the live panels' worker, kernel and data (`make live-assets`), served at fpulive/; the
    # page scripts are _static/fpulive_panel.js and _static/fpulive_parts.js (on every page; they do nothing
    # without a panel), after the loader they share, _static/fpulive_common.js.
    html_extra_path: ["_vendor", "_build/live"]
    # jupyter-book adds every _static/*.js at Sphinx's priority 800, in the order the folder lists them: the
    # shared loader comes first by its lower priority (its second entry, jupyter-book's, is dropped by
    # tools/sphinx_ext/offline_assets.py).
    html_js_files: [["fpulive_common.js", {"priority": 790}]]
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
    # The API reference (book/appendix_api.md): autodoc + napoleon, numpy-style docstrings.
    autodoc_member_order: bysource
    autodoc_typehints: none
    # Defaults as written (``claims=CLAIMS``), not the repr of their value.
    autodoc_preserve_defaults: true
    napoleon_google_docstring: false
    napoleon_use_param: false
    napoleon_use_rtype: false
    # Attributes sections render like Parameters: no second description of a dataclass's fields.
    napoleon_custom_sections: [["Attributes", "params_style"]]
    # No intersphinx (the book builds offline): the standard-library and third-party names the
    # docstrings link to stay unresolved, by name.
    nitpick_ignore_regex:
      - [py:class, "pathlib\\.Path|xarray\\.Dataset|distributed\\.(Client|LocalCluster)"]
      - [py:func, "fcntl\\.flock|os\\.(cpu_count|getloadavg)|time\\.perf_counter"]
