#!/usr/bin/env bash
# Fails when a function defined in src/ or apps/ is longer than 80 lines, counted from the first
# line of its declaration (template header included, comments before it not) to its
# closing brace; lambdas and local classes count as part of the function around them.
#   scripts/check-function-size.sh [--limit N] [--allow PATH:NAME]... [SOURCE_DIR]...
# SOURCE_DIRs default to the repository's src/ and apps/. PATH is relative to the repository (e.g.
# src/panicle3d/core/ply.cc), NAME the function's name as printed (e.g. ParseHeader,
# Rig::CameraFromPlant). More allowed functions can come from PANICLE3D_FUNCTION_SIZE_ALLOW
# (entries separated by spaces). An allowed function that is no longer too long is
# reported but does not fail the check.
#
# A scanner rather than clang-tidy's readability-function-size: it needs no build tree,
# reads the headers too and is fast enough for every test run, where clang-tidy parses
# every unit with its torch, PCL and OpenCV headers, and counts a function from its body's
# opening brace rather than from its declaration.
#   scripts/check-function-size.sh --list              every function's length
#   scripts/check-function-size.sh --expect FILE       the scanner's own test cases
set -euo pipefail
cd "$(dirname "$0")/.."
exec python3 - "$@" <<'PYTHON'
import argparse
import os
import re
import sys

# The two SIMD voxel-test kernels: one straight-line loop each over intrinsics, whose
# error bound (MakeSinglePrecisionFilter) is argued over exactly that sequence of
# operations; splitting them would hide it across functions.
ALLOWED = {
    "src/panicle3d/carving/voxel_test.cc:KeepSurvivorsFiltered",
    "src/panicle3d/carving/voxel_test.cc:KeepSurvivorsFiltered16",
}

PUNCTUATORS = sorted(
    ["::", "->", "==", "!=", "<=", ">=", "&&", "||", "+=", "-=", "*=", "/=", "%=", "&=", "|=", "^=",
     "<<=", ">>=", "<<", "++", "--", "...", "->*", ".*", "[[", "]]"],
    key=len, reverse=True)


class ScanError(Exception):
    pass


def tokens(text, path):
    """(token, line) pairs of C++ source without comments and preprocessor lines; string
    and character literals become the token '""'."""
    i, line, n = 0, 1, len(text)
    at_line_start = True
    while i < n:
        c = text[i]
        if c == "\n":
            line += 1
            i += 1
            at_line_start = True
            continue
        if c in " \t\r\f\v":
            i += 1
            continue
        if c == "\\" and i + 1 < n and text[i + 1] == "\n":
            i += 2
            line += 1
            continue
        if at_line_start and c == "#":
            # A directive runs to the end of the line, continuations included.
            while i < n and text[i] != "\n":
                if text[i] == "\\" and i + 1 < n and text[i + 1] == "\n":
                    line += 1
                    i += 1
                elif text.startswith("/*", i):
                    end = text.find("*/", i + 2)
                    if end < 0:
                        raise ScanError(f"{path}:{line}: unterminated comment")
                    line += text.count("\n", i, end)
                    i = end + 1
                i += 1
            continue
        at_line_start = False
        if text.startswith("//", i):
            end = text.find("\n", i)
            i = n if end < 0 else end
            continue
        if text.startswith("/*", i):
            end = text.find("*/", i + 2)
            if end < 0:
                raise ScanError(f"{path}:{line}: unterminated comment")
            line += text.count("\n", i, end)
            i = end + 2
            continue
        raw = re.match(r'(?:u8|u|U|L)?R"([^()\\\s]{0,16})\(', text[i:i + 24])
        if raw:
            close = ")" + raw.group(1) + '"'
            end = text.find(close, i + raw.end())
            if end < 0:
                raise ScanError(f"{path}:{line}: unterminated raw string")
            yield '""', line
            line += text.count("\n", i, end)
            i = end + len(close)
            continue
        prefix = re.match(r"(?:u8|u|U|L)?['\"]", text[i:i + 3])
        if prefix:
            quote = prefix.group(0)[-1]
            start_line = line
            i += prefix.end()
            while i < n and text[i] != quote:
                if text[i] == "\n":
                    raise ScanError(f"{path}:{start_line}: unterminated literal")
                i += 2 if text[i] == "\\" else 1
            i += 1
            yield '""', start_line
            continue
        if c.isdigit() or (c == "." and i + 1 < n and text[i + 1].isdigit()):
            # Numbers, digit separators (1'000) and exponents (1e-3, 0x1p+4) included.
            m = re.match(r"\.?[0-9](?:[eEpP][+-]|'[0-9a-zA-Z]|[0-9a-zA-Z_.])*", text[i:])
            yield m.group(0), line
            i += m.end()
            continue
        if c.isalpha() or c == "_":
            m = re.match(r"[A-Za-z_][A-Za-z_0-9]*", text[i:])
            yield m.group(0), line
            i += m.end()
            continue
        for p in PUNCTUATORS:
            if text.startswith(p, i):
                yield p, line
                i += len(p)
                break
        else:
            yield c, line
            i += 1


def matching(toks, open_index):
    """Index of the token closing the bracket at open_index."""
    pairs = {"{": "}", "(": ")", "[": "]"}
    stack = []
    for k in range(open_index, len(toks)):
        t = toks[k][0]
        if t in pairs:
            stack.append(pairs[t])
        elif t == "[[":
            stack.extend(["]", "]"])
        elif t == "]]":
            for _ in range(2):
                if not stack or stack.pop() != "]":
                    raise ScanError(f"line {toks[k][1]}: unbalanced ']]'")
            if not stack:
                return k
        elif t in ("}", ")", "]"):
            if not stack or stack.pop() != t:
                raise ScanError(f"line {toks[k][1]}: unbalanced '{t}'")
            if not stack:
                return k
    raise ScanError(f"line {toks[open_index][1]}: '{toks[open_index][0]}' is never closed")


NOT_NAMES = {"__attribute__", "alignas", "decltype", "__declspec", "noexcept", "throw", "sizeof"}


def parameter_list(head):
    """Index in head of the '(' opening the parameter list, or None."""
    depth, k = 0, 0
    while k < len(head):
        t = head[k]
        if t in ("(", "[", "[["):
            if t == "(" and depth == 0 and k > 0 and head[k - 1] not in NOT_NAMES:
                if head[k - 1] == "operator" and k + 1 < len(head) and head[k + 1] == ")":
                    k += 2  # operator(): the next '(' opens the parameter list
                    continue
                return k
            depth += 2 if t == "[[" else 1
        elif t in (")", "]", "]]"):
            depth -= 2 if t == "]]" else 1
        k += 1
    return None


def function_name(head, paren):
    """The (qualified) name before the parameter list at head[paren]."""
    for k in range(paren - 1, max(paren - 5, -1), -1):
        if head[k] == "operator":  # operator(), operator[], operator==, operator bool, ...
            op = head[k + 1:paren]
            text = " " + " ".join(op) if op and re.match(r"[A-Za-z_]", op[0]) else "".join(op)
            scope = "".join(_qualified(head, k - 2)) + "::" if k >= 2 and head[k - 1] == "::" else ""
            return scope + "operator" + text
    return "".join(_qualified(head, paren - 1))


def _qualified(head, k):
    """The qualified name ending at head[k], template arguments of its scopes dropped."""
    parts = [head[k]]
    k -= 1
    if k >= 0 and head[k] == "~":
        parts.insert(0, "~")
        k -= 1
    while k >= 1 and head[k] == "::":
        scope = k - 1
        if head[scope] == ">":  # Foo<T>::bar
            depth = 0
            while scope >= 0:
                depth += {">": 1, "<": -1}.get(head[scope], 0)
                if depth == 0:
                    break
                scope -= 1
            scope -= 1
        if scope < 0 or not re.match(r"[A-Za-z_]", head[scope]):
            break
        parts[0:0] = [head[scope], "::"]
        k = scope - 1
    return parts


def classify(head):
    """'namespace', 'class', 'function' or 'other' for the tokens before a '{' at
    namespace or class scope."""
    body = list(head)
    while body and body[0] in ("template", "typedef", "inline", "export"):
        if body[0] == "template" and len(body) > 1 and body[1] == "<":
            depth, k = 0, 1
            while k < len(body):
                depth += {"<": 1, ">": -1, ">>": -2}.get(body[k], 0)
                if depth <= 0:
                    break
                k += 1
            body = body[k + 1:]
        else:
            body = body[1:]
    if not body:
        return "other"
    if body[0] == "namespace" or (body[0] == "extern" and len(body) == 2 and body[1] == '""'):
        return "namespace"
    if body[0] in ("class", "struct", "union"):
        return "class"
    if body[0] == "enum":
        return "other"
    paren = parameter_list(body)
    if paren is None:
        return "other"
    for k, t in enumerate(body):
        if t == "=" and (k == 0 or body[k - 1] != "operator"):
            return "other"  # an initializer: a lambda, a table, ...
    return "function"


def has_initializer_list(head):
    """True if the head has a constructor's member-initializer colon after its parameters."""
    paren = parameter_list(head)
    depth = 0
    for t in head[paren:]:
        if t in ("(", "[", "{"):
            depth += 1
        elif t in (")", "]", "}"):
            depth -= 1
        elif t == ":" and depth == 0:
            return True
    return False


def class_name(head):
    """The name a class head declares: 'Widget' of 'class alignas(8) Widget final : Base {'."""
    k = next(i for i, t in enumerate(head) if t in ("class", "struct", "union")) + 1
    name = ""
    while k < len(head) and head[k] not in (":", "<"):
        if head[k] in ("(", "[["):
            depth = 0
            while k < len(head):
                depth += {"(": 1, ")": -1, "[[": 1, "]]": -1}.get(head[k], 0)
                if depth == 0:
                    break
                k += 1
        elif re.match(r"[A-Za-z_]", head[k]) and head[k] not in ("final", "alignas", "__attribute__"):
            name = head[k]
        k += 1
    return name


def functions(toks, path):
    """(name, first line, last line) of every function defined in the token list; member
    functions defined in their class are named Class::name."""
    found = []

    def scope(begin, end, prefix=""):
        head_start = begin
        k = begin
        while k < end:
            t = toks[k][0]
            if t in (";", "}"):
                head_start = k + 1
            elif t == ":" and k > head_start and toks[k - 1][0] in ("public", "private", "protected") \
                    and k - 1 == head_start:
                head_start = k + 1
            elif t in ("(", "[", "[["):
                k = matching(toks, k)
            elif t == "{":
                head = [x for x, _ in toks[head_start:k]]
                kind = classify(head)
                close = matching(toks, k)
                if kind == "function" and has_initializer_list(head) and head[-1] not in (")",) \
                        and (re.match(r"[A-Za-z_]", head[-1]) or head[-1] == ">"):
                    k = close + 1  # a member's brace initializer: the body comes later
                    continue
                if kind == "namespace":
                    scope(k + 1, close, prefix)
                elif kind == "class":
                    name = class_name(head)
                    scope(k + 1, close, prefix + name + "::" if name else prefix)
                elif kind == "function":
                    paren = parameter_list(head)
                    found.append((prefix + function_name(head, paren), toks[head_start][1], toks[close][1]))
                head_start = close + 1
                k = close
            elif t in (")", "]", "]]"):
                raise ScanError(f"{path}:{toks[k][1]}: unbalanced '{t}'")
            k += 1

    scope(0, len(toks))
    return found


def expect(path):
    with open(path, encoding="utf-8") as f:
        text = f.read()
    wanted = [m.group(1) + " " + m.group(2) for m in re.finditer(r"^// expect: (.+) (\d+)$", text, re.M)]
    try:
        got = [f"{name} {last - first + 1}" for name, first, last in functions(list(tokens(text, path)), path)]
    except ScanError as e:
        print(f"check-function-size: cannot scan {e}", file=sys.stderr)
        return 1
    if got == wanted:
        print(f"check-function-size: the {len(got)} functions of {path} scan as expected")
        return 0
    print(f"check-function-size: {path} scans as\n  " + "\n  ".join(got) + "\nbut expects\n  " +
          "\n  ".join(wanted), file=sys.stderr)
    return 1


def main():
    parser = argparse.ArgumentParser(description="Fails when a function in src/ exceeds the line limit.")
    parser.add_argument("--limit", type=int, default=80)
    parser.add_argument("--allow", action="append", default=[], metavar="PATH:NAME")
    parser.add_argument("--list", action="store_true", help="print every function's length")
    parser.add_argument("--expect", metavar="FILE",
                        help="check the scanner: FILE's functions must be its '// expect: NAME LINES' comments")
    parser.add_argument("source_dirs", nargs="*", default=["src", "apps"])
    args = parser.parse_args()
    if args.expect:
        return expect(args.expect)
    allowed = set(ALLOWED) | set(args.allow) | set(os.environ.get("PANICLE3D_FUNCTION_SIZE_ALLOW", "").split())
    paths = []
    for source_dir in args.source_dirs:
        for root, dirs, files in os.walk(source_dir):
            dirs.sort()
            paths += [os.path.join(root, f) for f in sorted(files) if f.endswith((".cc", ".h", ".cpp", ".hpp"))]
    if not paths:
        print(f"check-function-size: no C++ sources under {' '.join(args.source_dirs)}", file=sys.stderr)
        return 2
    too_long, allowed_seen, count = [], set(), 0
    for path in paths:
        with open(path, encoding="utf-8") as f:
            text = f.read()
        try:
            toks = list(tokens(text, path))
            found = functions(toks, path)
        except ScanError as e:
            message = str(e) if str(e).startswith(path) else f"{path}: {e}"
            print(f"check-function-size: cannot scan {message}", file=sys.stderr)
            return 2
        key_path = os.path.relpath(path).replace(os.sep, "/")
        for name, first, last in found:
            count += 1
            lines = last - first + 1
            if args.list:
                print(f"{lines:5d} {key_path}:{first}: {name}")
            if lines <= args.limit:
                continue
            key = f"{key_path}:{name}"
            if key in allowed:
                allowed_seen.add(key)
                print(f"{key_path}:{first}: {name} is {lines} lines (allowed)")
            else:
                too_long.append(f"{key_path}:{first}: {name} is {lines} lines (limit {args.limit})")
    for key in sorted(allowed - allowed_seen):
        print(f"note: {key} is allowed but no longer too long (or gone); drop it from the allow-list")
    for message in too_long:
        print(message, file=sys.stderr)
    if too_long:
        print(f"check-function-size: {len(too_long)} function(s) too long; split them into named steps",
              file=sys.stderr)
        return 1
    print(f"check-function-size: {count} functions in {len(paths)} files, none over {args.limit} lines")
    return 0


sys.exit(main())
PYTHON
