"""Whole-process start-up of the front door: best of N runs of each command, in seconds.

    python benchmarks/startup.py [--repeats 5]

Times ``python -m touchdown --help``, ``python -m touchdown params`` and ``python -c "import
touchdown"`` as separate processes (what a user waits for before a command does anything); run it
on an otherwise idle machine. ``tests/test_layers.py`` checks what these load, not how long they
take.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import time

COMMANDS = {
    "touchdown --help": [sys.executable, "-m", "touchdown", "--help"],
    "touchdown params": [sys.executable, "-m", "touchdown", "params"],
    "import touchdown": [sys.executable, "-c", "import touchdown"],
}


def best_of(command: list[str], repeats: int) -> float:
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        subprocess.run(command, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, check=True)
        times.append(time.perf_counter() - start)
    return min(times)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--repeats", type=int, default=5)
    args = parser.parse_args()
    for label, command in COMMANDS.items():
        print(f"{label}: {best_of(command, args.repeats):.2f} s")


if __name__ == "__main__":
    main()
