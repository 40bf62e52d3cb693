#!/usr/bin/env python3
"""README.md is a landing page, and it stays true (ctest docs.readme):

- at most 150 lines;
- every picture it shows exists in the repository and is small (below 300 kB);
- it gives the exact test command that CI runs (.ci/run);
- its table of subcommands has a row for every subcommand `biax --help` lists, and no other;
- every local file it links exists.

    check_readme.py SOURCE BIAX
"""
import os
import re
import subprocess
import sys


def main():
    source, binary = sys.argv[1], sys.argv[2]
    with open(os.path.join(source, "README.md"), encoding="utf-8") as f:
        text = f.read()
    lines = text.splitlines()
    problems = []
    if len(lines) > 150:
        problems.append(f"README.md has {len(lines)} lines, at most 150")

    pictures = re.findall(r"!\[[^\]]*\]\(([^)\s]+)\)", text) + re.findall(r'<img [^>]*src="([^"]+)"', text)
    if len(pictures) < 4:
        problems.append(f"README.md shows {len(pictures)} pictures, expected at least 4")
    for p in pictures:
        path = os.path.join(source, p)
        if not os.path.exists(path):
            problems.append(f"picture {p}: no such file")
        elif os.path.getsize(path) > 300_000:
            problems.append(f"picture {p}: {os.path.getsize(path)} bytes, keep it below 300 kB")

    with open(os.path.join(source, ".ci", "run"), encoding="utf-8") as f:
        ci = [l.strip() for l in f if "ctest" in l and not l.lstrip().startswith("#")]
    if not ci:
        problems.append(".ci/run has no ctest command")
    for command in ci:
        if command not in text:
            problems.append(f"README.md lacks the test command CI runs: {command}")

    help_text = subprocess.run([binary, "--help"], check=True, capture_output=True, text=True).stdout
    commands = re.findall(r"^  (\S+)\s", help_text.split("Subcommands:", 1)[1], re.M)
    rows = re.findall(r"^\| `biax ([a-z]+)[^`]*` \|", text, re.M)
    for c in commands:
        if c not in rows:
            problems.append(f"the table of subcommands has no row for biax {c}")
    for r in set(rows) - set(commands):
        problems.append(f"the table of subcommands lists biax {r}, which biax --help does not")

    for link in re.findall(r"(?<!!)\[[^\]]*\]\(([^)\s#]+)(?:#[^)]*)?\)", text):
        if not re.match(r"^[a-z]+:", link) and not os.path.exists(os.path.join(source, link)):
            problems.append(f"link {link}: no such file")

    for p in problems:
        print(f"check_readme: {p}", file=sys.stderr)
    print(f"check_readme: {len(lines)} lines, {len(pictures)} pictures, {len(commands)} subcommands, {len(problems)} problems")
    sys.exit(1 if problems else 0)


if __name__ == "__main__":
    main()
