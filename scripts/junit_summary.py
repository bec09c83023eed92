#!/usr/bin/env python3
"""Counts test cases in the JUnit XML files below a folder (gtest and rostest results).

Prints one line per failure, then "N passed, N failed[, N skipped]". Exits 1 when anything
failed or when no test ran at all, so a build that silently produced no tests cannot pass.
"""
import os
import sys
import xml.etree.ElementTree as ET


def cases(path):
    try:
        root = ET.parse(path).getroot()
    except ET.ParseError as err:
        yield os.path.basename(path), "failed", f"unreadable result file: {err}"
        return
    for case in root.iter("testcase"):
        name = f"{case.get('classname', '')}.{case.get('name', '')}"
        problem = case.find("failure")
        if problem is None:
            problem = case.find("error")
        if problem is not None:
            text = (problem.get("message") or problem.text or "").strip().splitlines()
            yield name, "failed", text[0] if text else ""
        elif case.find("skipped") is not None or case.get("status") == "notrun":
            yield name, "skipped", ""
        else:
            yield name, "passed", ""


def main():
    folder = sys.argv[1] if len(sys.argv) > 1 else "."
    counts = {"passed": 0, "failed": 0, "skipped": 0}
    files = []
    for dirpath, _, names in os.walk(folder):
        files += [os.path.join(dirpath, n) for n in names if n.endswith(".xml")]
    for path in sorted(files):
        for name, verdict, detail in cases(path):
            counts[verdict] += 1
            if verdict == "failed":
                print(f"FAILED {name} ({os.path.relpath(path, folder)}): {detail}")
    if not files:
        print(f"no JUnit result files under {folder}")
    line = f"{counts['passed']} passed, {counts['failed']} failed"
    if counts["skipped"]:
        line += f", {counts['skipped']} skipped"
    print(line)
    ran = counts["passed"] + counts["failed"]
    sys.exit(0 if ran > 0 and counts["failed"] == 0 else 1)


if __name__ == "__main__":
    main()
