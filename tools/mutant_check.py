"""Run chosen test functions with each surviving mutant of the last ``mutmut run`` active.

A quick check that new tests kill the survivors, without a new mutmut run: mutmut's
mutated package in ``mutants/`` switches a function to its mutant when
``MUTANT_UNDER_TEST`` names it, so each survivor (exit code 0 or 33 in
``mutants/*.py.meta``) is activated in turn and the given tests are called directly
(no fixtures; RuntimeWarnings from hopslite are errors, as in pytest.ini). A mutant
is killed when one of them raises. Run it from ``mutants/`` after copying the new
test files into ``mutants/tests/``:

    cd mutants && python ../tools/mutant_check.py --module maps tests/test_maps.py::test_a ...
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import sys
import warnings
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from mutation_score import SURVIVED  # noqa: E402  exit codes of a surviving mutant


def survivors(module: str | None) -> list[str]:
    names = []
    for meta in sorted(Path(".").rglob("*.py.meta")):
        codes = json.loads(meta.read_text())["exit_code_by_key"]
        names += [key for key, code in sorted(codes.items()) if code in SURVIVED]
    return [n for n in names if module is None or n.startswith(f"hopslite.{module}.")]


def load(test_id: str):
    path, name = test_id.split("::")
    modname = path.replace("/", ".").removesuffix(".py")
    if modname not in sys.modules:
        spec = importlib.util.spec_from_file_location(modname, path)
        module = importlib.util.module_from_spec(spec)
        sys.modules[modname] = module
        spec.loader.exec_module(module)
    return getattr(sys.modules[modname], name)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--module", help="only the survivors of hopslite.MODULE")
    parser.add_argument("tests", nargs="+", help="path/test_file.py::test_function")
    args = parser.parse_args(argv)
    sys.path.insert(0, ".")
    from mutmut.mutation.trampoline import set_mutant_under_test

    tests = [(t.split("::")[1], load(t)) for t in args.tests]
    names = survivors(args.module)
    alive = 0
    for name in names:
        set_mutant_under_test(name)
        killer = None
        for test_name, test in tests:
            try:
                with warnings.catch_warnings():
                    warnings.filterwarnings("error", category=RuntimeWarning, module="hopslite.*")
                    test()
            except BaseException as exc:  # noqa: BLE001 - any failure kills the mutant
                killer = f"{test_name}: {type(exc).__name__}"
                break
        alive += killer is None
        print(f"KILLED {name}  by {killer}" if killer else f"ALIVE  {name}", flush=True)
    set_mutant_under_test("")
    print(f"{len(names) - alive} killed, {alive} alive of {len(names)} survivors")
    return 0


if __name__ == "__main__":
    sys.exit(main())
