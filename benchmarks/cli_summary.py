"""Record what a README command of the `spectralrecip` CLI prints: its stdout, stderr and wall time.

Run: python benchmarks/cli_summary.py SUMMARY.txt -- COMMAND ...
e.g. python benchmarks/cli_summary.py benchmarks/fig3_summary.txt -- spectralrecip run
         cases/fig3_Xi0.1.toml cases/fig3_Xi1.toml cases/fig3_Xi5.toml cases/fig3_Xi20.toml
         -o out --plot docs/figures
The command runs from the repository root through the shell (so that `cases/appB_*.toml` is
expanded as in the README) and SUMMARY.txt gets: `# ` header lines with the command, the
commit and the start time (benchmarks/_provenance), its stdout, then `# --- stderr` and its
stderr, then its wall time and exit code. The figures are those the command itself writes.
"""

from __future__ import annotations

import argparse
import shlex
import subprocess
import time
from pathlib import Path

import _provenance

ROOT = Path(__file__).resolve().parents[1]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("summary", type=Path, help="the text file to write")
    ap.add_argument("command", nargs=argparse.REMAINDER, help="-- then the command, as in the README")
    args = ap.parse_args()
    words = args.command[1:] if args.command[:1] == ["--"] else args.command
    if not words:
        raise SystemExit("cli_summary.py: no command given (after --)")
    # the README spells globs unquoted: keep them unquoted for the shell
    cmd = " ".join(w if ("*" in w and " " not in w) else shlex.quote(w) for w in words)
    lines = _provenance.lines(cmd)
    lines[0] = f"Made by: {cmd}"
    head = "".join(f"# {line}\n" for line in lines)
    head += (
        f"# (written by `python benchmarks/cli_summary.py {args.summary} -- {cmd}`: stdout; stderr below)\n"
    )
    t = time.perf_counter()
    proc = subprocess.run(cmd, shell=True, cwd=ROOT, capture_output=True, text=True)
    wall = time.perf_counter() - t
    text = (
        head
        + proc.stdout
        + "# --- stderr\n"
        + proc.stderr
        + f"# --- wall time {wall:.1f} s (2-core machine shared with other jobs), exit code {proc.returncode}\n"
    )
    out = args.summary if args.summary.is_absolute() else ROOT / args.summary
    out.write_text(text)
    print(f"{out}: exit code {proc.returncode}, {wall:.1f} s")


if __name__ == "__main__":
    main()
