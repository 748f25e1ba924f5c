#!/usr/bin/env python3
# SPDX-License-Identifier: Apache-2.0
# Writes the Debian changelog of the packages (changelog.gz of a native package) from CHANGELOG.md.
#
#   debian_changelog.py CHANGELOG.md PACKAGE VERSION MAINTAINER OUT
#
# One entry per released section ("## 1.2.3"); the section "## Unreleased" goes into the entry of
# VERSION, the version being built, ahead of that version's own released items. Each item becomes
# one line: its bold headline and the sentence after it, else its first sentence. The date is $SOURCE_DATE_EPOCH's (for a
# reproducible package), else now.
import os
import re
import sys
import textwrap
import time


def sections(text):
    """[(title, [item text, ...]), ...] in the file's order."""
    out = []
    item = None
    for line in text.splitlines():
        heading = re.match(r"^## (.+?)\s*$", line)
        if heading:
            out.append((heading.group(1), []))
            item = None
        elif not out:
            continue
        elif line.startswith("- "):
            item = [line[2:].strip()]
            out[-1][1].append(item)
        elif item is not None and line.startswith("  ") and line.strip():
            item.append(line.strip())
        else:
            item = None
    return [(title, [" ".join(i) for i in items]) for title, items in out]


def first_sentence(text):
    return re.split(r"(?<=[.;])\s+(?=[A-Z`(*])", text.strip(), maxsplit=1)[0]


def summary(item):
    """The bold headline and the sentence after it, or the first sentence: markdown removed."""
    bold = re.match(r"^\*\*(.+?)\*\*\s*(.*)$", item)
    if bold:
        head = bold.group(1).strip()
        rest = first_sentence(bold.group(2)) if bold.group(2) else ""
        text = f"{head} {rest}"
    else:
        text = first_sentence(item)
    text = re.sub(r"[`*]", "", text).strip().rstrip(";:,")
    return text if text.endswith((".", "!", "?")) else text + "."


def main():
    changelog, package, version, maintainer, out = sys.argv[1:6]
    with open(changelog, encoding="utf-8") as f:
        parsed = sections(f.read())
    unreleased = [items for title, items in parsed if title.lower() == "unreleased"]
    entries = {}
    order = []
    for title, items in parsed:
        if re.fullmatch(r"[0-9][0-9A-Za-z.+~-]*", title):
            entries[title] = list(items)
            order.append(title)
    if version not in entries:
        entries[version] = []
        order.insert(0, version)
    for items in unreleased:
        entries[version][:0] = items
    epoch = int(os.environ.get("SOURCE_DATE_EPOCH", time.time()))
    date = time.strftime("%a, %d %b %Y %H:%M:%S +0000", time.gmtime(epoch))
    lines = []
    for v in order:
        lines.append(f"{package} ({v}) unstable; urgency=medium")
        lines.append("")
        for item in entries[v] or [f"Release {v}."]:
            lines.extend(
                textwrap.wrap(
                    summary(item), width=78,
                    initial_indent="  * ",
                    subsequent_indent="    ",
                    break_on_hyphens=False,
                )
            )
        lines.append("")
        lines.append(f" -- {maintainer}  {date}")
        lines.append("")
    with open(out, "w", encoding="utf-8") as f:
        f.write("\n".join(lines))


if __name__ == "__main__":
    main()
