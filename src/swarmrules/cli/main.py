"""The `swarmrules` console script: dispatch, and the error contract of SPEC §8."""

from __future__ import annotations

import sys

from swarmrules import __version__
from swarmrules.cli import (
    benchmark_cmd,
    discriminate_cmd,
    export_cmd,
    extract_cmd,
    metrics_cmd,
    render_cmd,
    simulate_cmd,
    snapshots_cmd,
    track_cmd,
)
from swarmrules.cli.args import Parser
from swarmrules.cli.common import set_quiet
from swarmrules.errors import InputError, one_line

COMMANDS = (simulate_cmd, metrics_cmd, extract_cmd, export_cmd, render_cmd, track_cmd)
COMMANDS += (benchmark_cmd, discriminate_cmd, snapshots_cmd)  # the experiments (issue 4)


def build_parser() -> Parser:
    parser = Parser(
        prog="swarmrules",
        description="Watch a swarm, write down the rules its agents follow.",
    )
    parser.add_argument("--version", action="version", version=f"swarmrules {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=Parser)
    for command in COMMANDS:
        command.add_parser(sub)
    for command_parser in sub.choices.values():
        command_parser.add_argument(
            "--quiet", action="store_true", help="no progress bars on stderr"
        )
    return parser


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    set_quiet(args.quiet)
    try:
        return args.run(args)
    except InputError as exc:
        sys.stderr.write(f"error: {one_line(str(exc))}\n")
        return 2
    except KeyboardInterrupt:
        sys.stderr.write("error: interrupted\n")
        return 130
    except BrokenPipeError:
        return 1
    except Exception as exc:  # the contract: never a traceback
        sys.stderr.write(f"error: {one_line(f'internal failure: {type(exc).__name__}: {exc}')}\n")
        return 1


if __name__ == "__main__":
    sys.exit(main())
