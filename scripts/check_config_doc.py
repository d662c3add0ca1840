#!/usr/bin/env python3
"""Cross-checks the configuration reference in docs/configuration.md against the YAML loader.

The loader (examples/vio/vio_config.cpp) registers a key by comparing it in an if/else chain
(`key == "max_cnt"`, in LoadVioConfig and ReadCameraKey) or by listing it in kIgnored (the
VINS-Mono/VINS-Fusion keys without an effect). The reference lists one key per table row, in
the first cell, between the config-reference markers; its "Accepted and ignored" table holds
the ignored ones. Reported, each with exit code 1:
  - a key of the code missing from the reference, or documented but unknown to the code;
  - a key ignored by the code but documented as used, or the reverse;
  - a key of config/*.yaml that the code does not accept.
Extraction is by pattern, so the script also fails when it finds no keys at all (the loader's
style changed and this script must follow it).

Usage: python3 scripts/check_config_doc.py [repository root]
"""
import pathlib
import re
import sys

ROOT = pathlib.Path(sys.argv[1] if len(sys.argv) > 1 else pathlib.Path(__file__).resolve().parents[1])
LOADER = ROOT / "examples/vio/vio_config.cpp"
DOC = ROOT / "docs/configuration.md"
CONFIGS = sorted((ROOT / "config").glob("*.yaml"))

BEGIN = "<!-- config-reference:begin"
END = "<!-- config-reference:end -->"
IGNORED_HEADING = "### Accepted and ignored"


def code_keys(text):
    """(all keys compared against, ignored keys) of vio_config.cpp."""
    compared = set(re.findall(r'\bkey\s*==\s*"([A-Za-z0-9_]+)"', text))
    m = re.search(r"kIgnored\[\]\s*=\s*\{(.*?)\};", text, re.S)
    ignored = set(re.findall(r'"([A-Za-z0-9_]+)"', m.group(1))) if m else set()
    return compared | ignored, ignored


def doc_keys(text):
    """(all documented keys, keys in the ignored table) of the reference section."""
    start, end = text.find(BEGIN), text.find(END)
    if start < 0 or end < start:
        sys.exit(f"{DOC}: the config-reference markers are missing")
    section = text[start:end]
    documented, ignored = set(), set()
    in_ignored = False
    for line in section.splitlines():
        if line.startswith("###"):
            in_ignored = line.strip() == IGNORED_HEADING
        m = re.match(r"\|\s*`([A-Za-z0-9_]+)`\s*\|", line)
        if not m:
            continue
        documented.add(m.group(1))
        if in_ignored:
            ignored.add(m.group(1))
    return documented, ignored


def yaml_keys(path):
    """Top-level keys of a configuration file (no YAML library: the stdlib only)."""
    keys = set()
    for line in path.read_text().splitlines():
        m = re.match(r"([A-Za-z_][A-Za-z0-9_]*)\s*:", line)
        if m:
            keys.add(m.group(1))
    return keys


def main():
    code_all, code_ignored = code_keys(LOADER.read_text())
    doc_all, doc_ignored = doc_keys(DOC.read_text())
    if len(code_all) < 50 or not code_ignored:
        sys.exit(f"{LOADER}: found only {len(code_all)} keys ({len(code_ignored)} ignored); "
                 "has the way keys are registered changed?")
    problems = []
    for k in sorted(code_all - doc_all):
        problems.append(f"{k}: accepted by {LOADER.name} but not in the reference")
    for k in sorted(doc_all - code_all):
        problems.append(f"{k}: in the reference but unknown to {LOADER.name}")
    for k in sorted((code_ignored - doc_ignored) & doc_all):
        problems.append(f"{k}: ignored by the code but documented as used")
    for k in sorted((doc_ignored - code_ignored) & code_all):
        problems.append(f"{k}: documented as ignored but used by the code")
    for path in CONFIGS:
        for k in sorted(yaml_keys(path) - code_all):
            problems.append(f"{k}: in {path.relative_to(ROOT)} but unknown to {LOADER.name}")
    for p in problems:
        print(p)
    print(f"{len(code_all)} keys in code ({len(code_ignored)} ignored), {len(doc_all)} in "
          f"{DOC.relative_to(ROOT)}, {len(CONFIGS)} configuration files: "
          f"{'OK' if not problems else f'{len(problems)} problem(s)'}")
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
