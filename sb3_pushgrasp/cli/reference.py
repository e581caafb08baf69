"""The command reference in Markdown, generated from the parser (docs/commands.md is this text;
a test holds them equal)."""

from __future__ import annotations

import argparse

from sb3_pushgrasp.cli.parser import build_parser

__all__ = ["markdown_commands"]


def _option_name(action: argparse.Action) -> str:
    if not action.option_strings:
        return (action.metavar or action.dest.upper()) + (" ..." if action.nargs in ("+", "*", argparse.REMAINDER) else "")
    flag = action.option_strings[-1]
    if action.nargs == 0:
        return flag
    placeholder = {int: "N", float: "X"}.get(action.type, action.dest.upper())  # type: ignore[call-overload]
    value = "{" + ",".join(map(str, action.choices)) + "}" if action.choices else (action.metavar or placeholder)
    return f"{flag} {value}" + (" ..." if action.nargs in ("+", "*") else "")


def _markdown_text(text: str) -> str:
    """Plain help text as Markdown: angle brackets escaped (GitHub would take ``<profile>`` for HTML)."""
    return text.replace("<", "&lt;").replace(">", "&gt;")


def markdown_commands(parser: argparse.ArgumentParser | None = None) -> str:
    """Every command with its description and options, in Markdown: docs/commands.md is this
    text (a test holds them equal), so the two cannot drift apart."""
    parser = parser or build_parser()
    commands = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    parts = []
    for name, sub in commands.choices.items():
        parts += [f"### `sb3-pushgrasp {name}`", "", _markdown_text(sub.description or ""), ""]
        rows = [a for a in sub._actions if a.dest not in ("help",)]
        if rows:
            parts += ["| option | meaning |", "| --- | --- |"]
            for action in rows:
                meaning = _markdown_text((action.help or "").replace("%%", "%")).replace("|", "\\|")
                parts.append(f"| `{_option_name(action).replace('|', chr(92) + '|')}` | {meaning} |")
            parts.append("")
    return "\n".join(parts).rstrip() + "\n"
