#!/usr/bin/env python3
"""Doxygen INPUT_FILTER: biax's headers comment in plain ``//``, and this makes those comments
Doxygen's, without changing a header (docs/Doxyfile.in).

- the comment block at the top of a header becomes the file's description: ``#pragma once``,
  which Doxygen does not need, becomes ``/// \\file`` above it;
- a comment block directly above a declaration (no blank line between) becomes that
  declaration's documentation (``///``);
- a comment after code on the same line becomes the member's (``///<``);
- any other comment (a block followed by a blank line, one above ``#include``) stays a comment.

The comments' text is escaped so that Doxygen reads it literally (no commands, HTML tags or
entities); its Markdown (lists, `code`) still applies. Line numbers are kept (one line out for one line in), so Doxygen's locations stay true.
"""
import re
import sys

COMMENT = re.compile(r"^(\s*)//(?!/)(.*)$")
TRAILING = re.compile(r"^(.*?[;,{}]\s*)//(?![/<])(.*)$")


def _text(comment):
    """A comment's text as Doxygen should read it literally: backslashes, @, < and > escaped (the
    headers write "<out>/history.csv", "\\r", "a -> b"; Doxygen would take them for commands and
    HTML tags)."""
    return (comment.replace("\\", "\\\\").replace("@", "\\@").replace("<", "\\<").replace(">", "\\>")
            .replace("&", "\\&").replace("$", "\\$").replace("#", "\\#"))


def _in_string(code):
    return code.count('"') % 2 == 1


def filter_lines(lines):
    out = list(lines)
    n = len(lines)
    i = 0
    seen_code = False
    while i < n:
        m = COMMENT.match(lines[i])
        if not m:
            stripped = lines[i].strip()
            if stripped == "#pragma once" and not seen_code:
                out[i] = "/// \\file"
            elif stripped:
                seen_code = True
                t = TRAILING.match(lines[i])
                if t and not _in_string(t.group(1)) and not stripped.startswith("#"):
                    out[i] = t.group(1) + "///<" + _text(t.group(2))
            i += 1
            continue
        # A block of whole-line comments: lines i .. j-1.
        j = i
        while j < n and COMMENT.match(lines[j]):
            j += 1
        following = lines[j].strip() if j < n else ""
        if not seen_code:
            # The header's own description.
            for k in range(i, j):
                c = COMMENT.match(lines[k])
                out[k] = c.group(1) + "///" + _text(c.group(2))
        elif following and not following.startswith("#") and not following.startswith("}"):
            for k in range(i, j):
                c = COMMENT.match(lines[k])
                out[k] = c.group(1) + "///" + _text(c.group(2))
        i = j
    return out


def main():
    with open(sys.argv[1], encoding="utf-8") as f:
        text = f.read()
    lines = text.split("\n")
    sys.stdout.write("\n".join(filter_lines(lines)))


if __name__ == "__main__":
    main()
