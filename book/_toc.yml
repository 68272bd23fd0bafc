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
      - file: notebooks/04_trajectories
      - file: notebooks/05_fuzzy_vs_pid
      - file: notebooks/06_leader_failure
      - file: notebooks/07_table2
  - caption: Beyond the paper
    chapters:
      - file: notebooks/08_robustness
      - file: notebooks/08b_benchmark
      - file: notebooks/09_many_robots
      - file: notebooks/10_performance
      - file: notebooks/11_limits
  - caption: Accounting
    chapters:
      - file: book/scorecard
      - file: book/errata
  - caption: API reference
    chapters:
      - file: book/api/formation
      - file: book/api/constants
      - file: book/api/numerics
      - file: book/api/stats
      - file: book/api/faults
      - file: book/api/kinematics
      - file: book/api/fuzzy
      - file: book/api/world
      - file: book/api/sensors
      - file: book/api/sim
      - file: book/api/controllers
      - file: book/api/metrics
      - file: book/api/studies
      - file: book/api/plotting
      - file: book/api/cli
