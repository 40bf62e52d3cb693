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
    """A comment's text as Doxygen should read it literally: backslashes, @, <, >, &, $, # and
    dashes escaped (the headers write "<out>/history.csv", "\\r", "a -> b", "--set"; Doxygen would
    take them for commands, HTML tags and entities, and "--" for a dash)."""
    text = (comment.replace("\\", "\\\\").replace("@", "\\@").replace("<", "\\<").replace(">", "\\>")
            .replace("&", "\\&").replace("$", "\\$").replace("#", "\\#")).replace("--", "\x00")
    return re.sub("\x00+-?", lambda m: "\\" + "-" * (2 * m.group(0).count("\x00") + m.group(0).endswith("-")), text)


def _block(texts):
    """The text of a block of comment lines. A run of lines indented by two spaces or more beyond
    the block's own text ("//   frames --decode--> BGR") after an empty comment line is a diagram
    or an example: it becomes a Markdown code block (indented four spaces, left as it is), the
    rest is escaped text."""
    out, verbatim = [], False
    for k, t in enumerate(texts):
        indented = t.startswith("   ") and t.strip()
        if indented and (verbatim or (k > 0 and not texts[k - 1].strip())):
            verbatim = True
            out.append("   " + t)
        else:
            verbatim = False
            out.append(_text(t))
    return out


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
        if not seen_code or (following and not following.startswith("#") and not following.startswith("}")):
            # The header's own description, or a declaration's.
            matches = [COMMENT.match(lines[k]) for k in range(i, j)]
            for k, text in zip(range(i, j), _block([c.group(2) for c in matches])):
                out[k] = matches[k - i].group(1) + "///" + text
        i = j
    return out


def main():
    with open(sys.argv[1], encoding="utf-8") as f:
        text = f.read()
    lines = text.split("\n")
    sys.stdout.write("\n".join(filter_lines(lines)))


if __name__ == "__main__":
    main()
