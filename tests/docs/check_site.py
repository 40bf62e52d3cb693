#!/usr/bin/env python3
"""Checks of the built documentation site (docs/build_docs.py's OUT/html), run by ctest:

    check_site.py links HTML
        every internal link and resource of every page resolves: the file exists and, for
        page.html#anchor, the anchor is an id of that page; a page that loads a script, a style
        sheet or an image from the network fails too (the site must work offline). This is the
        offline counterpart of sphinx's linkcheck, which fetches every external link.
    check_site.py config HTML BIAX
        every key that `BIAX <command> --print-config` prints, for every command whose --help
        offers --print-config, is a row (anchor config-<command>-<key>) of the configuration
        reference: a key missing from the generated reference fails.
    check_site.py chromium HTML PAGE... [--screenshots DIR]
        headless Chromium opens each page (relative to HTML) and every figure of its content has
        loaded and been laid out: each <img> complete with a natural size, and shown at a size
        above zero. With --screenshots, a PNG of each page's top is written there as well.
"""
import argparse
import html.parser
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile
import urllib.parse


class Page(html.parser.HTMLParser):
    def __init__(self):
        super().__init__(convert_charrefs=True)
        self.ids = set()
        self.refs = []  # (tag, attribute, value)

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        for key in ("id", "name"):
            if a.get(key) and (key == "id" or tag == "a"):
                self.ids.add(a[key])
        if tag == "a" and "href" in a:
            self.refs.append((tag, "href", a["href"]))
        elif tag == "link" and "href" in a:
            self.refs.append((tag, "href", a["href"]))
        elif tag in ("img", "script", "iframe", "source", "embed") and a.get("src"):
            self.refs.append((tag, "src", a["src"]))
        elif tag == "object" and a.get("data"):
            self.refs.append((tag, "data", a["data"]))


def parse(path, cache={}):
    if path not in cache:
        p = Page()
        with open(path, encoding="utf-8") as f:
            p.feed(f.read())
        cache[path] = p
    return cache[path]


def pages(root):
    for folder, _, files in os.walk(root):
        for f in files:
            if f.endswith(".html") and not f.startswith("_biax_probe_"):
                yield os.path.join(folder, f)


def check_links(root):
    problems, checked = [], 0
    for page in sorted(pages(root)):
        rel = os.path.relpath(page, root)
        for tag, attr, value in parse(page).refs:
            url = urllib.parse.urlsplit(value)
            if url.scheme in ("http", "https") or value.startswith("//"):
                if tag != "a":
                    problems.append(f"{rel}: <{tag} {attr}={value}> loads from the network")
                continue
            if url.scheme in ("mailto", "data", "javascript"):
                continue
            if url.scheme:
                problems.append(f"{rel}: <{tag} {attr}={value}>: unexpected scheme")
                continue
            checked += 1
            target = page if not url.path else os.path.normpath(os.path.join(os.path.dirname(page), urllib.parse.unquote(url.path)))
            if os.path.isdir(target):
                target = os.path.join(target, "index.html")
            if not os.path.exists(target):
                problems.append(f"{rel}: <{tag} {attr}={value}>: {os.path.relpath(target, root)} does not exist")
                continue
            if url.fragment and target.endswith(".html"):
                if urllib.parse.unquote(url.fragment) not in parse(target).ids:
                    problems.append(f"{rel}: <{tag} {attr}={value}>: no id '{url.fragment}' in {os.path.relpath(target, root)}")
    return problems, checked


def print_config_keys(binary, command):
    text = subprocess.run([binary] + command + ["--print-config"], check=True, capture_output=True, text=True).stdout
    keys, section = [], ""
    for line in text.splitlines():
        if line.startswith("#") or not line.strip():
            continue
        m = re.match(r"^\[([^\]]+)\]$", line)
        if m:
            section = m.group(1)
            continue
        m = re.match(r"^([A-Za-z0-9_]+) = ", line)
        if not m:
            raise SystemExit(f"check_site: biax {' '.join(command)} --print-config: cannot read the line {line!r}")
        keys.append(f"{section}.{m.group(1)}" if section else m.group(1))
    return keys


def commands_with_config(binary, prefix=()):
    text = subprocess.run([binary, *prefix, "--help"], check=True, capture_output=True, text=True).stdout
    found = [list(prefix)] if prefix and "--print-config" in text else []
    inside = False
    for line in text.splitlines():
        if line.startswith("Subcommands:"):
            inside = True
        elif inside and re.match(r"^  \S", line):
            found += commands_with_config(binary, tuple(prefix) + (line.split()[0],))
        elif inside and line and not line.startswith(" "):
            inside = False
    return found


def check_config(root, binary):
    page = os.path.join(root, "reference", "config.html")
    if not os.path.exists(page):
        return [f"{page}: the configuration reference is missing"], 0
    ids = parse(page).ids
    problems, checked = [], 0
    commands = commands_with_config(binary)
    if len(commands) < 5:
        problems.append(f"only {len(commands)} commands offer --print-config ({commands}): expected render, detect, track, simulate, calibrate")
    for command in commands:
        keys = print_config_keys(binary, command)
        if not keys:
            problems.append(f"biax {' '.join(command)} --print-config printed no key")
        for key in keys:
            checked += 1
            anchor = "config-" + "-".join(command) + "-" + key.replace(".", "-").replace("_", "-")
            if anchor not in ids:
                problems.append(f"biax {' '.join(command)}: key {key} is not in reference/config.html (no id {anchor})")
    return problems, checked


# Appended to a copy of the page, in the same folder (so every relative path resolves as it does
# for the page itself): after the page's load event, the state of every figure of the content.
PROBE = """
<script>
window.addEventListener("load", function () {
  var report = [];
  document.querySelectorAll("article img, [role=main] img, .body img").forEach(function (img) {
    var box = img.getBoundingClientRect();
    report.push({src: img.getAttribute("src"), complete: img.complete, naturalWidth: img.naturalWidth,
                 naturalHeight: img.naturalHeight, width: box.width, height: box.height});
  });
  var out = document.createElement("pre");
  out.id = "biax-figure-probe";
  out.textContent = JSON.stringify(report);
  document.body.appendChild(out);
});
</script>
"""


def chromium(args, profile):
    return ["timeout", "120", "chromium", "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
            "--disable-background-networking", "--disable-component-update", "--disable-sync", "--hide-scrollbars",
            f"--user-data-dir={profile}", "--virtual-time-budget=10000"] + args


def check_chromium(root, names, screenshots):
    problems, checked = [], 0
    with tempfile.TemporaryDirectory(prefix="biax_docs_chromium_") as profile:
        for name in names:
            page = os.path.abspath(os.path.join(root, name))
            if not os.path.exists(page):
                problems.append(f"{name}: no such page")
                continue
            with open(page, encoding="utf-8") as f:
                text = f.read()
            probe = os.path.join(os.path.dirname(page), "_biax_probe_" + os.path.basename(page))
            with open(probe, "w", encoding="utf-8") as f:
                f.write(text.replace("</body>", PROBE + "</body>", 1))
            try:
                dom = subprocess.run(chromium(["--dump-dom", "file://" + probe], profile), capture_output=True, text=True).stdout
            finally:
                os.remove(probe)
            m = re.search(r'<pre id="biax-figure-probe">(.*?)</pre>', dom, re.S)
            if not m:
                problems.append(f"{name}: Chromium did not run the page's scripts to the load event (no probe in the DOM)")
                continue
            figures = json.loads(html.unescape(m.group(1)))
            if not figures:
                problems.append(f"{name}: no figure in the page's content")
            for fig in figures:
                checked += 1
                if not (fig["complete"] and fig["naturalWidth"] > 0 and fig["naturalHeight"] > 0):
                    problems.append(f"{name}: figure {fig['src']} did not load (natural size {fig['naturalWidth']} x {fig['naturalHeight']})")
                elif not (fig["width"] > 50 and fig["height"] > 20):
                    problems.append(f"{name}: figure {fig['src']} is laid out at {fig['width']:.0f} x {fig['height']:.0f} px")
            print(f"check_site: {name}: {len(figures)} figures rendered: "
                  + ", ".join(f"{os.path.basename(f['src'])} {f['naturalWidth']}x{f['naturalHeight']}" for f in figures))
            if screenshots:
                os.makedirs(screenshots, exist_ok=True)
                shot = os.path.join(screenshots, name.replace("/", "_").replace(".html", ".png"))
                subprocess.run(chromium(["--window-size=1280,1600", f"--screenshot={shot}", "file://" + page], profile),
                               capture_output=True)
                if not os.path.exists(shot) or os.path.getsize(shot) < 10000:
                    problems.append(f"{name}: Chromium wrote no screenshot {shot}")
                else:
                    print(f"check_site: screenshot {shot}")
    return problems, checked


def main():
    parser = argparse.ArgumentParser()
    sub = parser.add_subparsers(dest="what", required=True)
    p = sub.add_parser("links")
    p.add_argument("html")
    p = sub.add_parser("config")
    p.add_argument("html")
    p.add_argument("biax")
    p = sub.add_parser("chromium")
    p.add_argument("html")
    p.add_argument("pages", nargs="+")
    p.add_argument("--screenshots")
    args = parser.parse_args()
    if args.what == "links":
        problems, checked = check_links(args.html)
        what = "internal links and resources"
    elif args.what == "config":
        problems, checked = check_config(args.html, args.biax)
        what = "configuration keys"
    else:
        if not shutil.which("chromium"):
            problems, checked = ["chromium is not installed (setup.sh installs it)"], 0
        else:
            problems, checked = check_chromium(args.html, args.pages, args.screenshots)
        what = "figures"
    for problem in problems:
        print(f"check_site: {problem}", file=sys.stderr)
    print(f"check_site {args.what}: {checked} {what} checked, {len(problems)} problems")
    sys.exit(1 if problems or checked == 0 else 0)


if __name__ == "__main__":
    main()
