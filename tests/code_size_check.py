#!/usr/bin/env python3
"""No product file over 500 lines, no function over 80 lines without a reason.

Product files are the C++ sources and headers under core/, storage/, api/, server/ and
clients/ (tests, benchmarks and generated files are not product). A function may be
longer than 80 lines only when the comment block directly above it says why, with the
words "long because" (e.g. "// Long because the 13 gates read best as one table.").

Functions are found by a brace scan over the text with comments and string literals
blanked: a "{" that opens at namespace or class level after a ")" (optionally followed by
const, noexcept, override, a trailing return type or a constructor's initialiser list)
starts a function body. Usage: code_size_check.py [REPO_ROOT] [--list N].
Exits 1 and names every offender; prints the longest functions with --list.
"""
import pathlib
import re
import sys

MAX_FILE_LINES = 500
MAX_FUNCTION_LINES = 80
PRODUCT_DIRS = ("core", "storage", "api", "server", "clients")
SUFFIXES = (".cc", ".h", ".cc.in")
SCOPE_KEYWORDS = re.compile(r"\b(namespace|class|struct|union|enum)\b[^;()]*$|extern\s+\"C\"\s*$")
NOT_FUNCTION = re.compile(r"(=|\breturn\b|\bstruct\b|\bclass\b|\benum\b|\bunion\b)\s*[^()]*$")


def blank_comments_and_strings(text: str) -> str:
    """Same length and line breaks; comments, string and char literals become spaces."""
    out = []
    i, n = 0, len(text)
    while i < n:
        c = text[i]
        if text.startswith("//", i):
            j = text.find("\n", i)
            j = n if j < 0 else j
            out.append(" " * (j - i))
            i = j
        elif text.startswith("/*", i):
            j = text.find("*/", i + 2)
            j = n if j < 0 else j + 2
            out.append(re.sub(r"[^\n]", " ", text[i:j]))
            i = j
        elif text.startswith('R"', i):
            m = re.match(r'R"([^(\s]*)\(', text[i:])
            if not m:
                out.append(c)
                i += 1
                continue
            end = text.find(")" + m.group(1) + '"', i)
            j = n if end < 0 else end + len(m.group(1)) + 2
            out.append(re.sub(r"[^\n]", " ", text[i:j]))
            i = j
        elif c in "\"'":
            j = i + 1
            while j < n and text[j] != c and text[j] != "\n":
                j += 2 if text[j] == "\\" else 1
            j = min(j + 1, n)
            out.append(" " * (j - i))
            i = j
        else:
            out.append(c)
            i += 1
    return "".join(out)


def functions(path: pathlib.Path):
    """Yields (first_line, line_count, signature_line_text) of every function body."""
    raw = path.read_text(encoding="utf-8")
    text = blank_comments_and_strings(raw)
    raw_lines = raw.split("\n")
    stack = []  # per open brace: "scope", "function" or "block"
    start = 0
    func_start_line = 0
    for i, c in enumerate(text):
        if c == "{":
            in_function = "function" in stack
            before = text[start:i]
            start = i + 1
            if in_function:
                stack.append("block")
                continue
            head = " ".join(before.split())
            if SCOPE_KEYWORDS.search(head) or not head:
                stack.append("scope")
            elif ")" in head and not NOT_FUNCTION.search(head.split(")")[-1]):
                stack.append("function")
                # The signature starts after the previous ; { or } — its first non-blank line.
                offset = i - len(before) + (len(before) - len(before.lstrip()))
                func_start_line = text.count("\n", 0, offset) + 1
            else:
                stack.append("block")  # an initialiser, an array, an enum body...
        elif c == "}":
            start = i + 1
            if not stack:
                continue
            kind = stack.pop()
            if kind == "function" and "function" not in stack:
                end_line = text.count("\n", 0, i) + 1
                yield func_start_line, end_line - func_start_line + 1, raw_lines
        elif c == ";":
            if "function" not in stack:
                start = i + 1


def reason_above(raw_lines, first_line: int) -> bool:
    """True when the comment block right above line `first_line` says "long because"."""
    k = first_line - 2
    block = []
    while k >= 0 and raw_lines[k].strip().startswith(("//", "/*", "*")):
        block.append(raw_lines[k])
        k -= 1
    return "long because" in " ".join(block).lower()


def main(argv) -> int:
    root = pathlib.Path(argv[1]) if len(argv) > 1 and not argv[1].startswith("--") else (
        pathlib.Path(__file__).resolve().parent.parent)
    listing = int(argv[argv.index("--list") + 1]) if "--list" in argv else 0
    problems, seen = [], []
    for top in PRODUCT_DIRS:
        for path in sorted((root / top).rglob("*")):
            if not path.is_file() or not path.name.endswith(SUFFIXES):
                continue
            if "node_modules" in path.parts:
                continue
            rel = path.relative_to(root)
            lines = path.read_text(encoding="utf-8").count("\n")
            if lines > MAX_FILE_LINES:
                problems.append(f"{rel}: {lines} lines, over {MAX_FILE_LINES}")
            for first, count, raw_lines in functions(path):
                seen.append((count, f"{rel}:{first}"))
                if count > MAX_FUNCTION_LINES and not reason_above(raw_lines, first):
                    problems.append(f"{rel}:{first}: a function of {count} lines, over "
                                    f"{MAX_FUNCTION_LINES}, with no 'long because' comment above")
    for count, where in sorted(seen, reverse=True)[:listing]:
        print(f"{count:5d}  {where}")
    for p in problems:
        print(p, file=sys.stderr)
    print(f"{len(seen)} functions read; {len(problems)} over the limits", file=sys.stderr)
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
