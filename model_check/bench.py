"""Temporary: the benchmark module is being written (replace this whole file)."""

import argparse


def add_parser(sub: "argparse._SubParsersAction[argparse.ArgumentParser]") -> None:
    sub.add_parser("bench", help="benchmark the explorer (being written)")


def run_bench(args: argparse.Namespace) -> int:
    print("bench: not written yet")
    return 2
