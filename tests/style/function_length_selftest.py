#!/usr/bin/env python3
"""Checks function_length.py on small sources whose function lengths are known by construction."""
import os
import sys
import tempfile

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from function_length import long_functions  # noqa: E402


def body(lines):
    return "".join(f"  x += {i};\n" for i in range(lines))


# Each case: source text, limit, the start lines and lengths the checker must report.
CASES = [
    ("free function of 82 lines (80 of body + head + brace)",
     "int f() {\n" + body(80) + "}\n", 80, [(82, 1)]),
    ("free function of exactly the limit",
     "int f() {\n" + body(78) + "}\n", 80, []),
    ("member function in a class, const, in a namespace",
     "namespace a {\nstruct S {\n  int g() const {\n" + body(80) + "  }\n};\n}\n", 80, [(82, 3)]),
    ("constructor with an initialiser list",
     "S::S() : x_(0) {\n" + body(80) + "}\n", 80, [(82, 1)]),
    ("braces inside a raw string, a string, a char and comments do not count",
     'const char* k = R"({ { {)";\nint f() {\n  auto s = "{"; char c = \'{\'; // {\n'
     "  /* { */\n" + body(3) + "}\n", 4, [(7, 2)]),
    ("an aggregate at namespace scope is no function",
     "const int t[] = {\n" + body(90).replace("x += ", "").replace(";", ",") + "};\n", 80, []),
    ("a lambda inside a function counts towards it",
     "int f() {\n  auto l = [] {\n" + body(79) + "  };\n}\n", 80, [(83, 1)]),
]


def main():
    failed = 0
    for name, source, limit, expected in CASES:
        with tempfile.NamedTemporaryFile("w", suffix=".cpp", delete=False) as f:
            f.write(source)
        got = long_functions(f.name, limit)
        os.unlink(f.name)
        if got != expected:
            print(f"function_length self-test FAILED: {name}: expected {expected}, got {got}")
            failed += 1
    print(f"function_length self-test: {len(CASES) - failed} of {len(CASES)} cases right")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
