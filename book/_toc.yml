# Paths are relative to the repository root (the build runs from there).
format: jb-book
root: book/intro
parts:
  - caption: The reproduction
    chapters:
      - file: notebooks/00_setting
      - file: notebooks/01_kinematics
      - file: notebooks/02_fuzzy
      - file: notebooks/03_worlds
      - file: notebooks/05_fuzzy_vs_pid
  - caption: Beyond the paper
    chapters:
      - file: notebooks/11_limits
  - caption: Accounting
    chapters:
      - file: book/scorecard
      - file: book/errata
