#!/usr/bin/env python3
"""Checks of the documentation, run by CTest (tests/docs/CMakeLists.txt):

    check_docs.py ROOT links     every relative link of every .md resolves: the file exists, and an #anchor into a
                                 Markdown file names one of its headings (GitHub's anchor rule)
    check_docs.py ROOT modules   every module (src/<module>/) has docs/modules/<module>.md, which names each of its
                                 public headers (sceneflow/<module>/<file>.hpp); docs/architecture.md names every module
    check_docs.py ROOT hygiene   no doc holds a machine's path or speaks of sessions; outside docs/experiments/ (whose
                                 run logs record the code version of each run) and docs/reports/ (generated reports,
                                 whose provenance names their code) no doc cites a commit hash
    check_docs.py ROOT readme    README.md is at most 250 lines and has the user guide's sections in order

Each failure is one line naming the file (and line); the exit status is 1 when any check fails.
"""
import os
import re
import sys

SKIP_DIRS = {"build", "node_modules", "out", "runs", ".git", "experiments", "data"}
# experiments/ at the root holds raw run outputs; docs/experiments/ is walked (only the root's is skipped).


def markdown_files(root):
    for base, dirs, files in os.walk(root):
        rel = os.path.relpath(base, root)
        if rel == ".":
            dirs[:] = [d for d in dirs if d not in SKIP_DIRS and not d.startswith("build")]
        for f in files:
            if f.endswith(".md"):
                yield os.path.join(base, f)


def strip_code(text):
    """The text with fenced code blocks and inline code replaced by blanks (line numbers kept)."""
    out, fenced = [], False
    for line in text.split("\n"):
        if line.lstrip().startswith("```"):
            fenced = not fenced
            out.append("")
            continue
        out.append("" if fenced else re.sub(r"`[^`]*`", "``", line))
    return out


def anchor(heading):
    """GitHub's anchor of a heading: lower case, markup and punctuation dropped, spaces to hyphens."""
    h = re.sub(r"`([^`]*)`", r"\1", heading.strip())
    h = re.sub(r"\[([^\]]*)\]\([^)]*\)", r"\1", h)
    h = h.lower()
    h = re.sub(r"[^\w\- ]", "", h, flags=re.UNICODE)
    return h.replace(" ", "-")


def anchors_of(path, cache={}):
    if path not in cache:
        names, seen = set(), {}
        with open(path, encoding="utf-8") as f:
            fenced = False
            for line in f:
                if line.lstrip().startswith("```"):
                    fenced = not fenced
                    continue
                m = None if fenced else re.match(r"^(#{1,6})\s+(.*?)\s*#*\s*$", line)
                if m:
                    a = anchor(m.group(2))
                    n = seen.get(a, 0)
                    seen[a] = n + 1
                    names.add(a if n == 0 else f"{a}-{n}")
        cache[path] = names
    return cache[path]


def check_links(root):
    errors = []
    link = re.compile(r"!?\[[^\]]*\]\(([^)\s]+)(?:\s+\"[^\"]*\")?\)")
    for md in markdown_files(root):
        with open(md, encoding="utf-8") as f:
            lines = strip_code(f.read())
        for number, line in enumerate(lines, 1):
            for target in link.findall(line):
                if re.match(r"^[a-z]+:", target) or target.startswith("mailto:"):
                    continue
                path, _, frag = target.partition("#")
                dest = md if not path else os.path.normpath(os.path.join(os.path.dirname(md), path))
                where = f"{os.path.relpath(md, root)}:{number}"
                if not os.path.exists(dest):
                    errors.append(f"{where}: link to {target}: no such file")
                elif frag and dest.endswith(".md") and frag not in anchors_of(dest):
                    errors.append(f"{where}: link to {target}: no heading with that anchor")
    return errors


def check_modules(root):
    errors = []
    src = os.path.join(root, "src")
    modules = sorted(d for d in os.listdir(src) if os.path.isfile(os.path.join(src, d, "CMakeLists.txt")))
    if not modules:
        return [f"{src}: no modules found"]
    for module in modules:
        doc = os.path.join(root, "docs", "modules", module + ".md")
        if not os.path.isfile(doc):
            errors.append(f"docs/modules/{module}.md: missing (module src/{module}/ has no doc)")
            continue
        with open(doc, encoding="utf-8") as f:
            text = f.read()
        inc = os.path.join(root, "include", "sceneflow", module)
        headers = sorted(h for h in os.listdir(inc) if h.endswith(".hpp")) if os.path.isdir(inc) else []
        for h in headers:
            if f"sceneflow/{module}/{h}" not in text:
                errors.append(f"docs/modules/{module}.md: does not name the public header sceneflow/{module}/{h}")
        for named in re.findall(rf"sceneflow/{module}/([\w.]+\.hpp)", text):
            if named not in headers:
                errors.append(f"docs/modules/{module}.md: names sceneflow/{module}/{named}, which does not exist")
    arch = os.path.join(root, "docs", "architecture.md")
    if not os.path.isfile(arch):
        errors.append("docs/architecture.md: missing")
    else:
        with open(arch, encoding="utf-8") as f:
            text = f.read()
        for module in modules:
            if f"modules/{module}.md" not in text:
                errors.append(f"docs/architecture.md: does not link the module doc modules/{module}.md")
    return errors


def check_hygiene(root):
    errors = []
    machine = re.compile(r"(/work/|/tmp/|/home/|/root/)")
    session = re.compile(r"\bsessions?\b", re.IGNORECASE)
    commit = re.compile(r"\b(?:commit|at|from|since)\s+`?([0-9a-f]{7,40})`?\b")
    docs_like = [os.path.join(root, "README.md"), os.path.join(root, "CONTRIBUTING.md"),
                 os.path.join(root, "models", "README.md")]
    for base, _, files in os.walk(os.path.join(root, "docs")):
        docs_like += [os.path.join(base, f) for f in files if f.endswith(".md")]
    for md in docs_like:
        if not os.path.isfile(md):
            continue
        rel = os.path.relpath(md, root)
        in_log = rel.startswith((os.path.join("docs", "experiments") + os.sep, os.path.join("docs", "reports") + os.sep))
        with open(md, encoding="utf-8") as f:
            for number, line in enumerate(f, 1):
                if machine.search(line):
                    errors.append(f"{rel}:{number}: a machine's path: {machine.search(line).group(1)}")
                if session.search(line):
                    errors.append(f"{rel}:{number}: speaks of sessions (say what was done, not when)")
                m = commit.search(line)
                if m and not in_log and re.search(r"[0-9]", m.group(1)) and re.search(r"[a-f]", m.group(1)):
                    errors.append(f"{rel}:{number}: cites commit {m.group(1)} (run logs belong in docs/experiments/)")
    return errors


README_SECTIONS = ["Quick start", "Install", "Scene flow for your own LiDAR", "Shipped models",
                   "Reproducing the paper", "Training on your own unlabeled data", "Commands", "Formats",
                   "C++ API", "Documentation", "Development", "Citation and licence"]


def check_readme(root):
    path = os.path.join(root, "README.md")
    with open(path, encoding="utf-8") as f:
        lines = f.read().split("\n")
    errors = []
    if len(lines) > 251:  # a final newline makes one empty element
        errors.append(f"README.md: {len(lines) - 1} lines, more than 250")
    headings = [l[3:].strip() for l in strip_code("\n".join(lines)) if l.startswith("## ")]
    at = 0
    for wanted in README_SECTIONS:
        found = [i for i, h in enumerate(headings) if h.startswith(wanted)]
        if not found:
            errors.append(f"README.md: no section '## {wanted}'")
        elif found[0] < at:
            errors.append(f"README.md: section '## {wanted}' is out of order")
        else:
            at = found[0]
    return errors


def main():
    if len(sys.argv) != 3 or sys.argv[2] not in ("links", "modules", "hygiene", "readme"):
        sys.exit("usage: check_docs.py ROOT links|modules|hygiene|readme")
    root, what = sys.argv[1], sys.argv[2]
    errors = {"links": check_links, "modules": check_modules, "hygiene": check_hygiene, "readme": check_readme}[what](root)
    for e in errors:
        print(e)
    if errors:
        sys.exit(f"check_docs {what}: {len(errors)} problem(s)")


if __name__ == "__main__":
    main()
