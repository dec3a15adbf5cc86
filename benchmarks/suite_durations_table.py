"""Table of the slowest tests of two ``pytest --durations=N`` outputs (before, after), as in
benchmarks/test_suite_timing.md: ``python benchmarks/suite_durations_table.py BEFORE.txt AFTER.txt [30]``."""

import re
import sys


def load(path: str) -> dict[tuple[str, str], float]:
    """{(test id, call | setup | teardown): seconds} from a pytest --durations report."""
    d = {}
    for line in open(path):
        m = re.match(r"\s*([\d.]+)s (call|setup|teardown)\s+(\S+)", line)
        if m:
            d[(m.group(3), m.group(2))] = float(m.group(1))
    return d


def main() -> None:
    before, after = load(sys.argv[1]), load(sys.argv[2])
    n = int(sys.argv[3]) if len(sys.argv) > 3 else 30
    keys = sorted(set(before) | set(after), key=lambda k: -max(before.get(k, 0.0), after.get(k, 0.0)))

    def f(v: float | None) -> str:
        return f"{v:.1f}" if v is not None else "(not among the slowest listed)"

    print("| test | phase | before (s) | after (s) |\n|---|---|---|---|")
    for k in keys[:n]:
        print(f"| {k[0]} | {k[1]} | {f(before.get(k))} | {f(after.get(k))} |")


if __name__ == "__main__":
    main()
