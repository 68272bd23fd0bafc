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
  extra_extensions:
    - sphinx-mathjax-offline   # serves MathJax 3 from the PyPI package, no CDN
  config:
    html_show_copyright: false
    nb_merge_streams: true
    suppress_warnings: ["mystnb.unknown_mime_type"]
