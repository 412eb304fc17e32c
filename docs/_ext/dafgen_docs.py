"""Two small Sphinx helpers for the dafgen docs.

``abs_bars``
    The project's docstrings are plain text with Unicode maths, and write absolute values and
    norms as ``|x|``. reStructuredText reads ``|x|`` as a substitution reference and fails the
    build ("Undefined substitution referenced"). This hook escapes every ``|`` that stands in
    ordinary docstring text (not inside an inline literal ````...````, not in a literal block
    after ``::``, not in a doctest line), before numpydoc parses the docstring. Nothing else
    is changed: every other docutils or numpydoc warning still fails the build.

``cli-help``
    ``.. cli-help:: COMMAND`` inserts the ``--help`` text of ``dafgen COMMAND`` (or of
    ``dafgen`` itself with no argument), taken from the real parser when the docs are
    built, so the CLI page cannot drift from the command line.
"""

import argparse
import re

from docutils import nodes
from docutils.parsers.rst import Directive

_LITERAL = re.compile(r"(``.+?``)")


def _escape_line(line):
    parts = _LITERAL.split(line)
    for i in range(0, len(parts), 2):  # even parts lie outside inline literals
        parts[i] = re.sub(r"(?<!\\)\|", r"\\|", parts[i])
    return "".join(parts)


def escape_abs_bars(lines):
    """Escape ``|`` in ordinary text of a docstring, in place (see the module docstring)."""
    in_block = False
    block_indent = 0
    expect_block = False
    for i, line in enumerate(lines):
        stripped = line.lstrip()
        indent = len(line) - len(stripped)
        if in_block:
            if stripped and indent <= block_indent:
                in_block = False
            else:
                continue
        if expect_block and stripped:
            if indent > block_indent:
                in_block = True
                expect_block = False
                continue
            expect_block = False
        if stripped.startswith((">>>", "...")):
            continue
        if "|" in line:
            lines[i] = _escape_line(line)
        if stripped.endswith("::"):
            expect_block = True
            block_indent = indent
    return lines


def _process_docstring(app, what, name, obj, options, lines):
    escape_abs_bars(lines)


def _subparsers(parser):
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            return action.choices
    return {}


class CliHelp(Directive):
    """``.. cli-help:: [COMMAND]``: the real ``dafgen [COMMAND] --help`` as a literal block."""

    optional_arguments = 1
    has_content = False

    def run(self):
        import os

        from dafgen.cli import parser as make_parser

        os.environ["COLUMNS"] = "92"  # argparse wraps to this width
        top = make_parser()
        top.prog = "dafgen"
        if self.arguments:
            name = self.arguments[0]
            choices = _subparsers(top)
            if name not in choices:
                raise self.error(f"cli-help: no dafgen command {name!r}; known: "
                                 + ", ".join(choices))
            text = choices[name].format_help()
        else:
            text = top.format_help()
        block = nodes.literal_block(text, text)
        block["language"] = "text"
        return [block]


def setup(app):
    # before numpydoc (priority 500) rewrites the docstring into reST
    app.connect("autodoc-process-docstring", _process_docstring, priority=100)
    app.add_directive("cli-help", CliHelp)
    return {"parallel_read_safe": True, "parallel_write_safe": True}
