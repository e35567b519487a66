"""``formation-params FILE [key=value ...]``: validate a parameter file, print the result.

Exit status 0 for a good file, 2 for a bad one (one line on stderr naming the
file, the key, the value and the reason). ``formation-params --markdown`` prints
docs/parameters.md instead (``param_docs``).
"""

from __future__ import annotations

import argparse
import sys

import yaml

from ..core.params.files import format_params, load_params_file
from ..core.params.specs import ParameterError
from .param_docs import render


def main(argv: list[str] | None = None) -> int:
    """Entry point of ``formation-params``."""
    ap = argparse.ArgumentParser(prog="formation-params", description=__doc__.splitlines()[0])
    ap.add_argument("file", nargs="?",
                    help="YAML parameter file (ROS 2 form or the thesis's flat form)")
    ap.add_argument("overrides", nargs="*", metavar="key=value",
                    help="values applied over the file's (thesis key names)")
    ap.add_argument("--node", default="follower", help="ROS 2 node section to read besides /**")
    ap.add_argument("--markdown", action="store_true",
                    help="print the parameter reference (docs/parameters.md) and exit")
    args = ap.parse_args(argv)
    if args.markdown:
        print(render(), end="")
        return 0
    if args.file is None:
        ap.error("the following arguments are required: file")
    overrides = {}
    for item in args.overrides:
        key, sep, raw = item.partition("=")
        if not sep:
            print(f"formation-params: {item!r}: expected key=value", file=sys.stderr)
            return 2
        overrides[key] = yaml.safe_load(raw)
    warnings: list[str] = []
    try:
        params = load_params_file(args.file, overrides, warnings=warnings, node_name=args.node)
    except ParameterError as e:
        print(f"formation-params: {e}", file=sys.stderr)
        return 2
    for w in warnings:
        print(f"warning: {w}", file=sys.stderr)
    print(f"# {args.file}: {params.law} law")
    print(format_params(params))
    return 0


if __name__ == "__main__":
    sys.exit(main())
