#!/usr/bin/env python3
"""Lists the functions of the product code whose body is longer than a line limit.

usage: function_length.py [--max-lines N] FILE...
Exit status 1 if any function body is longer than N lines (default 80), 0 otherwise.

A lexical scan, not a C++ parser: it strips comments, string, character and raw-string
literals, then matches braces. A brace opens a function body when it sits at namespace or
class scope and the text before it ends like a function head (a closing parenthesis, maybe
followed by const / noexcept / override / a trailing return type, or a constructor's
initialiser list). Lambdas and blocks inside a function count towards that function.
"""
import argparse
import re
import sys

HEAD_END = re.compile(
    r"\)\s*(const\s*)?(noexcept\s*)?(override\s*)?(final\s*)?(->\s*[\w:<>,\s*&]+)?$")
SCOPE_HEAD = re.compile(r"\b(namespace|struct|class|union|enum)\b[^;()]*$|extern\s*\"C\"\s*$")


def strip_literals(text):
    """Blanks comments and literals, keeping newlines so that line numbers stay right."""
    out = []
    i, n = 0, len(text)
    while i < n:
        c = text[i]
        if text.startswith("//", i):
            j = text.find("\n", i)
            i = n if j < 0 else j
        elif text.startswith("/*", i):
            j = text.find("*/", i + 2)
            j = n if j < 0 else j + 2
            out.append("\n" * text.count("\n", i, j))
            i = j
        elif c == "R" and text.startswith('R"', i) and not (i and (text[i - 1].isalnum() or text[i - 1] == "_")):
            k = text.find("(", i + 2)
            delim = ")" + text[i + 2:k] + '"'
            j = text.find(delim, k)
            j = n if j < 0 else j + len(delim)
            out.append('""' + "\n" * text.count("\n", i, j))
            i = j
        elif c in "\"'":
            j = i + 1
            while j < n and text[j] != c:
                j += 2 if text[j] == "\\" else 1
            out.append(c + c)
            i = j + 1
        else:
            out.append(c)
            i += 1
    return "".join(out)


def long_functions(path, max_lines):
    text = strip_literals(open(path, encoding="utf-8", errors="replace").read())
    found = []
    stack = []  # one entry per open brace: "scope", "function" or "block"
    line = 1
    head_start = 0  # index where the text since the last ; { } begins
    function_start_line = 0
    for i, c in enumerate(text):
        if c == "\n":
            line += 1
        elif c in ";{}":
            if c == "{":
                head = " ".join(text[head_start:i].split())
                at_scope = all(kind == "scope" for kind in stack)
                if not at_scope:
                    kind = "block"
                elif SCOPE_HEAD.search(head) and not head.endswith(")"):
                    kind = "scope"
                elif HEAD_END.search(head) or re.search(r"\)\s*:\s*\w", head):
                    kind = "function"
                    function_start_line = line
                else:
                    kind = "scope"  # an initialiser or aggregate at scope: no function body
                stack.append(kind)
            elif c == "}" and stack:
                kind = stack.pop()
                if kind == "function":
                    length = line - function_start_line + 1
                    if length > max_lines:
                        found.append((length, function_start_line))
            head_start = i + 1
    return found


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--max-lines", type=int, default=80)
    parser.add_argument("files", nargs="+")
    args = parser.parse_args()
    failures = 0
    for path in args.files:
        for length, start in long_functions(path, args.max_lines):
            print(f"{path}:{start}: function body of {length} lines (limit {args.max_lines})")
            failures += 1
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
