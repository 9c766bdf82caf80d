"""Benchmark of the MVF solvers: ``python benchmarks/bench_solver.py [--quick] [--json] [--plot PATH]``."""

from polypus.bench import main

raise SystemExit(main())
