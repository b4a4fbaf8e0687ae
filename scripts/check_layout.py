#!/usr/bin/env python3
"""Checks the source layout rules of the project on the tracked C++ and Python files.

  * every C++ file is formatted as .clang-format says (clang-format --dry-run --Werror);
  * no source file is longer than 800 lines;
  * no C++ function body (a TEST, a lambda-holding function, a pybind11 module) is
    longer than 120 lines, counted from the line of its opening brace to the line of
    its closing one.

usage: scripts/check_layout.py [FILE...]   (default: every tracked *.cpp, *.h, *.hpp, *.py)
Exit status 0 when every rule holds, 1 otherwise (each violation printed).
"""
import re
import shutil
import subprocess
import sys

MAX_FUNCTION_LINES = 120
MAX_FILE_LINES = 800
CXX = (".cpp", ".h", ".hpp")


def blank_literals(src):
    """The source with comments and string/char literals blanked (newlines kept)."""
    out, i, n = [], 0, len(src)
    while i < n:
        if src.startswith("//", i):
            j = src.find("\n", i)
            i = n if j < 0 else j
            continue
        if src.startswith("/*", i):
            j = src.find("*/", i + 2)
            j = n if j < 0 else j + 2
            out.append("\n" * src.count("\n", i, j))
            i = j
            continue
        raw = re.match(r'R"([^(\s]{0,16})\(', src[i : i + 20])
        if raw and (i == 0 or not (src[i - 1].isalnum() or src[i - 1] == "_")):
            end = ")" + raw.group(1) + '"'
            j = src.find(end, i)
            j = n if j < 0 else j + len(end)
            out.append('""' + "\n" * src.count("\n", i, j))
            i = j
            continue
        c = src[i]
        if c in "\"'" and not (c == "'" and i > 0 and src[i - 1].isdigit()):  # 1'000 separators
            j = i + 1
            while j < n and src[j] != c and src[j] != "\n":
                j += 2 if src[j] == "\\" else 1
            out.append(c + c)
            i = j + 1
            continue
        out.append(c)
        i += 1
    return "".join(out)


def long_functions(path):
    """(lines, first line, signature) of every function body over the limit."""
    s = blank_literals(open(path, encoding="utf-8").read())
    found, stack = [], []  # stack of (kind, line, signature)
    head_start, line = 0, 1
    for i, c in enumerate(s):
        in_function = any(k == "fn" for k, _, _ in stack)
        if c == "\n":
            line += 1
        elif c == ";" and not in_function:
            head_start = i + 1
        elif c == "{":
            head = s[head_start:i]
            if in_function:
                kind = "block"
            elif re.search(r"\b(namespace|class|struct|union|enum)\b[^()]*$", head) or re.search(
                r'extern\s*""\s*$', head
            ):
                kind = "scope"
            elif "(" in head and not head.rstrip().endswith("="):
                kind = "fn"
            else:
                kind = "block"
            signature = " ".join(head.split())[-90:] if kind == "fn" else ""
            stack.append((kind, line, signature))
            head_start = i + 1
        elif c == "}":
            if stack:
                kind, first, signature = stack.pop()
                if kind == "fn" and line - first + 1 > MAX_FUNCTION_LINES:
                    found.append((line - first + 1, first, signature))
            if not any(k == "fn" for k, _, _ in stack):
                head_start = i + 1
    return found


def main(argv):
    files = argv or subprocess.run(
        ["git", "ls-files", "*.cpp", "*.h", "*.hpp", "*.py"], capture_output=True, text=True, check=True
    ).stdout.split()
    problems = 0
    for path in files:
        with open(path, encoding="utf-8") as f:
            n = sum(1 for _ in f)
        if n > MAX_FILE_LINES:
            print(f"{path}: {n} lines, more than {MAX_FILE_LINES}: split it along its seams")
            problems += 1
        if path.endswith(CXX):
            for lines, first, signature in long_functions(path):
                print(f"{path}:{first}: a function of {lines} lines, more than "
                      f"{MAX_FUNCTION_LINES}: {signature}")
                problems += 1
    cxx = [p for p in files if p.endswith(CXX)]
    clang_format = shutil.which("clang-format")
    if clang_format is None:
        print("check_layout: clang-format not found (scripts/install-deps.sh installs it)")
        problems += 1
    elif cxx:
        r = subprocess.run([clang_format, "--dry-run", "--Werror", *cxx], capture_output=True, text=True)
        if r.returncode != 0:
            unformatted = sorted({l.split(":")[0] for l in r.stderr.splitlines() if ": error:" in l})
            for p in unformatted:
                print(f"{p}: not formatted as .clang-format says (run: clang-format -i {p})")
            problems += max(1, len(unformatted))
    print(f"check_layout: {len(files)} files, {problems} problem(s)")
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
