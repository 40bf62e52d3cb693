"""The configuration and command-line references, generated from the biax executable at build time.

``.. biax-config:: simulate`` (in MyST: a ```{biax-config} simulate``` fence) runs
``$BIAX_BINARY simulate --print-schema`` and lays out every key of that command's schema as a
table per section: key, type, default, accepted range or values, unit and meaning. Nothing is typed
in by hand, so the reference cannot drift from the code; tests/docs/check_config_reference.py
checks, through the independent route of ``--print-config``, that every key of every command is on
the built page.

``.. biax-cli::`` lays out ``biax --help`` and every subcommand's ``--help`` (found by walking the
"Subcommands:" lists), each under a rubric with the anchor ``cli-<command>``.

Each key's row carries the anchor ``config-<command>-<key with dots as dashes>``, so a guide page
links a key as ``[loading.sigma3](../reference/config.md#config-simulate-loading-sigma3)``.
"""
import json
import os
import re
import subprocess

from docutils import nodes
from docutils.parsers.rst import Directive
from sphinx.errors import ExtensionError


def _binary():
    binary = os.environ.get("BIAX_BINARY")
    if not binary or not os.path.exists(binary):
        raise ExtensionError(f"biax docs: BIAX_BINARY (the biax executable) is not set or missing: {binary!r}")
    return binary


def _schema(command):
    out = subprocess.run([_binary()] + command.split() + ["--print-schema"], check=True, capture_output=True, text=True)
    return json.loads(out.stdout)


def _help(command):
    binary = _binary()
    out = subprocess.run([binary] + command + ["--help"], check=True, capture_output=True, text=True)
    # The usage line names the executable as it was called.
    return out.stdout.replace(binary, "biax").rstrip() + "\n"


def subcommands(help_text):
    """The names listed under "Subcommands:" in a CLI11 help text."""
    names, inside = [], False
    for line in help_text.splitlines():
        if line.startswith("Subcommands:"):
            inside = True
        elif inside and re.match(r"^  \S", line):
            names.append(line.split()[0])
        elif inside and line and not line.startswith(" "):
            inside = False
    return names


def command_tree(prefix=()):
    """[(command words, help text)] for biax and every subcommand, depth first."""
    text = _help(list(prefix))
    tree = [(list(prefix), text)]
    for name in subcommands(text):
        tree += command_tree(tuple(prefix) + (name,))
    return tree


def _number(v):
    if float(v).is_integer() and abs(v) < 1e15:
        return str(int(v))
    return f"{v:g}"


def range_text(key):
    """The accepted values of one key, as the schema's check applies them."""
    if key["choices"]:
        return "one of: " + ", ".join(key["choices"])
    lo, hi = key["min"], key["max"]
    if key["type"] in ("bool", "string") or (lo is None and hi is None):
        return ""
    if lo is not None and hi is not None:
        return ("[" if key["min_inclusive"] else "(") + _number(lo) + ", " + _number(hi) + ("]" if key["max_inclusive"] else ")")
    if lo is not None:
        return ("≥ " if key["min_inclusive"] else "> ") + _number(lo)
    return ("≤ " if key["max_inclusive"] else "< ") + _number(hi)


def anchor(command, key):
    return "config-" + command.replace(" ", "-") + "-" + key.replace(".", "-").replace("_", "-")


def _cell(content):
    entry = nodes.entry()
    if isinstance(content, nodes.Node):
        entry += content
    else:
        entry += nodes.paragraph(text=content)
    return entry


class BiaxConfig(Directive):
    required_arguments = 1
    final_argument_whitespace = True
    has_content = False

    def run(self):
        command = self.arguments[0].strip()
        schema = _schema(command)
        sections = {}
        for key in schema["keys"]:
            section = key["key"].rsplit(".", 1)[0] if "." in key["key"] else ""
            sections.setdefault(section, []).append(key)
        result = []
        headers = ["key", "value", "meaning"]
        widths = [30, 28, 42]
        for section, keys in sections.items():
            result.append(nodes.rubric(text=f"[{section}]" if section else "top level"))
            table = nodes.table(classes=["biax-config"])
            group = nodes.tgroup(cols=len(headers))
            table += group
            for w in widths:
                group += nodes.colspec(colwidth=w)
            head = nodes.thead()
            row = nodes.row()
            for h in headers:
                row += _cell(h)
            head += row
            group += head
            body = nodes.tbody()
            for key in keys:
                row = nodes.row(ids=[anchor(command, key["key"])])
                name = nodes.entry()
                name += nodes.paragraph("", "", nodes.literal(text=key["key"]))
                name += nodes.paragraph(text=key["type"])
                row += name
                value = nodes.entry()
                value += nodes.paragraph("", "", nodes.Text("default "), nodes.literal(text=key["default"]))
                accepted = range_text(key)
                if accepted:
                    value += nodes.paragraph(text="accepted " + accepted)
                value += nodes.paragraph(text="unit " + key["unit"])
                row += value
                row += _cell(key["help"])
                body += row
            group += body
            result.append(table)
        return result


class BiaxCli(Directive):
    has_content = False

    def run(self):
        result = []
        for words, text in command_tree():
            name = " ".join(["biax"] + words)
            result.append(nodes.rubric(text=name, ids=["cli-" + "-".join(words or ["biax"])]))
            result.append(nodes.literal_block(text, text, language="none"))
        return result


def setup(app):
    app.add_directive("biax-config", BiaxConfig)
    app.add_directive("biax-cli", BiaxCli)
    return {"version": "1", "parallel_read_safe": True, "parallel_write_safe": True}
