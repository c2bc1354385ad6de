"""``python -m proofs [--quick] [--quiet] [name ...]``: run the proof scripts and print a
table.

Exit status 0 when every script passed, 1 otherwise.  ``--quick`` is the CI profile.  On a
terminal a progress bar on standard error names the script running (the full profile
takes minutes); piped, or with ``--quiet``, there is none.
"""

from __future__ import annotations

import argparse
import importlib
import sys
import time

from qigraph.progress import bar, wanted

from . import SCRIPTS


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m proofs", description=__doc__)
    parser.add_argument("--quick", action="store_true", help="the CI profile (smaller sizes)")
    parser.add_argument("--verbose", "-v", action="store_true",
                        help="print each script's full result, not only the table")
    parser.add_argument("--quiet", "-q", action="store_true", help="no progress bar")
    parser.add_argument("names", nargs="*", metavar="name",
                        help="scripts to run (default: all): " + ", ".join(SCRIPTS))
    args = parser.parse_args(argv)
    unknown = [name for name in args.names if name not in SCRIPTS]
    if unknown:
        parser.error(f"unknown script {unknown[0]!r}; choose from {', '.join(SCRIPTS)}")
    start = time.perf_counter()
    results = []
    names = args.names or list(SCRIPTS)
    with bar(total=len(names), desc="proofs", enabled=wanted(quiet=args.quiet),
             unit="script") as tick:
        for name in names:
            tick.describe(f"proofs/{name}.py")
            result = importlib.import_module(f"proofs.{name}").run(quick=args.quick)
            results.append((name, result))
            tick(1)
            if args.verbose or not result.passed:
                print(result, end="\n\n", flush=True)
    width = max(len(r.result) for _, r in results)
    script = max(len(f"proofs/{name}.py") for name, _ in results)
    print(f"{'result':<{width}}  {'script':<{script}}  {'status':<7} {'seconds':>8}")
    for name, r in results:
        print(f"{r.result:<{width}}  {f'proofs/{name}.py':<{script}}  "
              f"{'passed' if r.passed else 'FAILED':<7} {r.seconds:8.1f}")
    failed = [name for name, r in results if not r.passed]
    mode = "quick" if args.quick else "full"
    print(f"{len(results) - len(failed)} of {len(results)} passed ({mode} profile, "
          f"{time.perf_counter() - start:.1f} s)")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
