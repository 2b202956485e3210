"""The ``lunarsweep`` command line (placeholder until the subcommands land)."""

from __future__ import annotations

import argparse


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="lunarsweep")
    parser.parse_args(argv)
    return 0
