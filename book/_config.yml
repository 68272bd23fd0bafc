# Jupyter Book 1.x configuration. Build from the repository root (see Makefile):
#   jupyter-book build . --config book/_config.yml --toc book/_toc.yml --path-output book -W -n --keep-going
title: "Leader-follower formation with interval type-2 fuzzy logic: an open reproduction"
author: formation contributors
copyright: "2026"
logo: ""
only_build_toc_files: true
exclude_patterns: [".venv", "**/.ipynb_checkpoints", "book/_build", "README.md", ".pytest_cache", ".hypothesis"]

execute:
  execute_notebooks: force      # every build reruns every notebook
  timeout: 600
  allow_errors: false           # a failing cell is a build error (with -W)
  stderr_output: show

parse:
  myst_enable_extensions:
    - amsmath
    - dollarmath
    - colon_fence
    - deflist

html:
  use_issues_button: false
  use_repository_button: false
  use_edit_page_button: false
  use_multitoc_numbering: false
  extra_footer: ""
  comments:
    hypothesis: false
    utterances: false

launch_buttons:
  notebook_interface: classic
  binderhub_url: ""
  colab_url: ""
  thebe: false

sphinx:
  local_extensions:
    offline_assets: _ext        # drops thebe's CDN script, fails the build on any CDN address
    api_docs: _ext              # the API pages: references, numbered references, summaries
  extra_extensions:
    - sphinx-mathjax-offline   # serves MathJax 3 from the PyPI package, no CDN
    # The API reference (book/api/): autodoc reads the docstrings, napoleon their numpy style,
    # autosummary draws each page's table of names. All three ship with Sphinx.
    - sphinx.ext.autodoc
    - sphinx.ext.autosummary
    - sphinx.ext.napoleon
  config:
    html_static_path: ["book/_static"]   # relative to the repository root, the book's source
    html_css_files: ["book.css"]
    html_show_copyright: false
    nb_merge_streams: true
    suppress_warnings: ["mystnb.unknown_mime_type"]
    autosummary_generate: false      # tables only: the pages document the members themselves
    autodoc_member_order: bysource
    autodoc_typehints: none          # the numpy docstrings give every type
    autodoc_preserve_defaults: true  # defaults as the source writes them: sensor=SensorModel()
    add_module_names: false          # signatures read `simulate(...)`, the page says where
    toc_object_entries_show_parents: hide
    napoleon_google_docstring: false
    napoleon_numpy_docstring: true
    # Types stay text, as written ("(N, 3) array_like", "ndarray, shape (T + 1, runs)"): as
    # cross-references each word would be a target, and numpy's and pandas' have no inventory
    # offline. An Attributes section reads like Parameters, for the same reason (napoleon would
    # make each attribute a directive whose type must parse as Python).
    napoleon_use_param: false
    napoleon_use_rtype: false
    napoleon_custom_sections: [["Attributes", "params_style"]]
    # Offline there is no intersphinx: references to other libraries show as code, unlinked.
    nitpick_ignore_regex:
      - ["py:.*", "(numpy|scipy|pandas|matplotlib|concurrent|numba|control)([.].*)?"]
