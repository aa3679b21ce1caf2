#!/usr/bin/env python3
"""Mechanical mutants of the lines a change touched, for scripts/mutate --random.

    scripts/mutants.py --base REV [--until REV2] --count N [--seed S] [--paths src include apps]

Prints N mutants (JSON, one per line: file, line, column, operator, before, after), drawn at random (the
seed fixes the draw) from every mutation the operators below can make on the lines added or changed since
REV (up to REV2, default the working tree) in C++ sources; scripts/mutate finds each line again in the tree
it mutates by its text, nearest the line number. Comments, string literals, #include lines and asserts are left alone: a mutant there
changes no behaviour a test could see, and would only inflate the survivors.

The operators are the classic ones (Offutt's selective set, as mutation tools such as Mull and Dextool
apply them): swap the operands of a non-commutative operator, flip a sign, flip or loosen a comparison,
swap && and ||, shift an integer constant by one (off-by-one in an index or a bound), replace a floating
constant, drop a term of a sum, swap min and max, negate a condition.
"""
import argparse
import json
import random
import re
import subprocess
import sys

CXX = (".cpp", ".h", ".hpp", ".comp")  # not .inc: generated tables (colormaps), data rather than logic

# Each operator: a name and a function from a (code-only) line to a list of (start, end, replacement).
def sites(pattern, repl):
    rx = re.compile(pattern)
    def gen(code):
        out = []
        for m in rx.finditer(code):
            r = repl(m) if callable(repl) else m.expand(repl)
            if r is not None and r != m.group(0):
                out.append((m.start(), m.end(), r))
        return out
    return gen

IDENT = r"[A-Za-z_][A-Za-z_0-9]*(?:\.[A-Za-z_][A-Za-z_0-9]*|->[A-Za-z_][A-Za-z_0-9]*|\[[^\[\]]*\]|\([^()]*\))*"
OPERAND = r"(?:" + IDENT + r"|[0-9][0-9.eE+-]*[fF]?)"

def float_literal(m):
    v = m.group(0)
    body = v.rstrip("fF")
    suffix = v[len(body):]
    try:
        x = float(body)
    except ValueError:
        return None
    if x == 0.0:
        return "1.0" + suffix
    return repr(x * 2.0) + suffix if abs(x) < 1e300 else None

def int_literal(m):
    v = int(m.group(1))
    return m.group(0).replace(m.group(1), str(v + 1), 1)

OPERATORS = [
    # swap operands of - and / (a - b -> b - a)
    ("swap-operands", sites(r"(?<![\w.)\]])(" + OPERAND + r") ([-/]) (" + OPERAND + r")(?![\w(\[.])",
                            lambda m: m.group(3) + " " + m.group(2) + " " + m.group(1))),
    ("flip-sign", sites(r"(?<=[\w)\]]) ([+-]) (?=[\w(])", lambda m: " " + ("-" if m.group(1) == "+" else "+") + " ")),
    ("flip-comparison", sites(r" (<=|>=|<|>|==|!=) ", lambda m: " " + {"<": ">=", ">": "<=", "<=": ">", ">=": "<",
                                                                       "==": "!=", "!=": "=="}[m.group(1)] + " ")),
    ("loosen-comparison", sites(r" (<=|>=|<|>) ", lambda m: " " + {"<": "<=", ">": ">=", "<=": "<", ">=": ">"}[m.group(1)] + " ")),
    ("swap-logical", sites(r" (&&|\|\|) ", lambda m: " " + ("||" if m.group(1) == "&&" else "&&") + " ")),
    ("off-by-one", sites(r"(?<![\w.])([0-9]+)(?![\w.])(?!\s*[a-zA-Z_])", int_literal)),
    ("replace-constant", sites(r"(?<![\w.])[0-9]+\.[0-9]*(?:[eE][-+]?[0-9]+)?[fF]?(?![\w.])|(?<![\w.])[0-9]+[eE][-+]?[0-9]+[fF]?(?![\w.])",
                               float_literal)),
    ("drop-term", sites(r" \+ (" + OPERAND + r")(?=[ ;,)])", "")),
    ("swap-min-max", sites(r"\bstd::(min|max)\(", lambda m: "std::" + ("max" if m.group(1) == "min" else "min") + "(")),
    ("negate-condition", sites(r"\b(if|while) \(", lambda m: m.group(1) + " (!")),
]

def code_only(line):
    """The line with comments and string/char literals blanked (same length), so operators see code only."""
    out, i, n = [], 0, len(line)
    while i < n:
        c = line[i]
        if line.startswith("//", i):
            out.append(" " * (n - i))
            break
        if c in "\"'":
            q = c
            j = i + 1
            while j < n and line[j] != q:
                j += 2 if line[j] == "\\" else 1
            j = min(j + 1, n)
            out.append(q + " " * (j - i - 2) + q if j - i >= 2 else " " * (j - i))
            i = j
            continue
        out.append(c)
        i += 1
    return "".join(out)[:n]

def changed_lines(base, until, paths):
    """(file, line number, text) of every line added or changed since base (up to until), in C++ sources."""
    revs = [base] + ([until] if until else [])
    diff = subprocess.run(["git", "diff", "-U0", "--no-color"] + revs + ["--"] + paths, capture_output=True, text=True, check=True).stdout
    out, file, line = [], None, 0
    for d in diff.splitlines():
        if d.startswith("+++ "):
            file = d[6:] if d.startswith("+++ b/") else None
        elif d.startswith("@@"):
            m = re.search(r"\+(\d+)(?:,(\d+))?", d)
            line = int(m.group(1))
        elif d.startswith("+") and file and file.endswith(CXX):
            out.append((file, line, d[1:]))
            line += 1
    return out

def skip(text):
    s = text.strip()
    return (not s or len(s) > 400 or s.startswith(("#", "//", "*", "/*", "static_assert", "BRUME_CHECK", "assert")) or
            "printf" in s or s.startswith(("std::string", "\"")))

def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--base", required=True)
    ap.add_argument("--until", default="")
    ap.add_argument("--count", type=int, required=True)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--paths", nargs="*", default=["src", "include", "apps"])
    a = ap.parse_args()
    candidates = []
    for file, no, text in changed_lines(a.base, a.until, a.paths):
        if skip(text):
            continue
        code = code_only(text)
        for name, gen in OPERATORS:
            for start, end, repl in gen(code):
                after = text[:start] + repl + text[end:]
                candidates.append({"file": file, "line": no, "column": start + 1, "operator": name,
                                   "before": text, "after": after})
    rng = random.Random(a.seed)
    rng.shuffle(candidates)
    print(f"# {len(candidates)} mutants possible on the lines changed since {a.base}; {min(a.count, len(candidates))} drawn (seed {a.seed})",
          file=sys.stderr)
    for c in candidates[:a.count]:
        print(json.dumps(c))

if __name__ == "__main__":
    main()
