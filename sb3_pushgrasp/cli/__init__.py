"""The ``sb3-pushgrasp`` command line (also ``python -m sb3_pushgrasp``)."""

from __future__ import annotations

import sys
from collections.abc import Sequence

from sb3_pushgrasp.allocator import keep_heap
from sb3_pushgrasp.cli.commands import UsageError
from sb3_pushgrasp.cli.parser import DESCRIPTIONS, build_parser
from sb3_pushgrasp.cli.reference import markdown_commands

__all__ = ["DESCRIPTIONS", "UsageError", "build_parser", "main", "markdown_commands"]


def _is_usage_error(error: Exception) -> bool:
    """Bad input the user can fix: a bad argument, a bad value, weights that cannot be had."""
    if isinstance(error, (UsageError, ValueError)):
        return True
    backbones = sys.modules.get("sb3_pushgrasp.policies.backbones")  # not loaded: the error is not one of its
    return backbones is not None and isinstance(error, backbones.WeightsUnavailableError)


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command; bad input prints one line and returns 2. Torch and PyBullet load inside
    the commands, so ``--help`` and usage errors answer at once."""
    argv = list(sys.argv[1:] if argv is None else argv)
    if argv[:1] == ["zoo"] and argv[1:2] not in (["-h"], ["--help"]):
        argv = ["zoo", "--", *argv[1:]]  # every later argument belongs to RL-Zoo
    args = build_parser().parse_args(argv)
    keep_heap()  # every command that trains or plays runs faster; no result changes
    try:
        return int(args.handler(args))
    except Exception as error:
        if not _is_usage_error(error):
            raise
        print(f"sb3-pushgrasp {args.command}: error: {error}", file=sys.stderr)
        return 2
