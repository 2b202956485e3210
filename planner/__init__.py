"""lunarsweep planner: scenarios, coverage, stances, ordering, drives, the plan file, the CLI."""

__version__ = "0.1.0"
