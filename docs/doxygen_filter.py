#!/usr/bin/env python3
"""Doxygen input filter for shellspace's headers (docs/Doxyfile, FILTER_PATTERNS).

The headers keep plain `//` comments. On the fly, for Doxygen only, this turns
  - the file's top comment (`// shellspace/name.h` and the `//` lines after it) into
    the file's documentation (`/** @file ... */`),
  - a `//` comment block directly above a declaration at namespace or class scope
    (no blank line in between) into a `///` documentation block of that declaration,
  - a trailing `// text` after a member or enumerator (`...;` or `...,` at class or
    enum scope) into `///< text`.
Comments inside function bodies and comments followed by a blank line stay plain
comments. The output has the input's line count, so Doxygen's line numbers match.

    doxygen_filter.py HEADER          print the filtered header
    doxygen_filter.py --check H...    fail unless every header has a file comment of
                                      at least two lines naming it (shellspace/name.h)
"""
import os
import re
import sys

SCOPE_HEAD = re.compile(r'\b(namespace|struct|class|union|enum)\b|extern\s+"C"')


def code_part(line):
    """The line without its // comment and string/char literal contents."""
    out, i, quote = [], 0, None
    while i < len(line):
        c = line[i]
        if quote:
            if c == '\\':
                i += 2
                continue
            if c == quote:
                quote = None
            i += 1
            continue
        if c in '"\'':
            quote = c
        elif line.startswith('//', i):
            break
        out.append(c)
        i += 1
    return ''.join(out)


def trailing_comment_at(line):
    """Index of a trailing // comment after code, or -1."""
    code = code_part(line)
    if len(code) == len(line) or not code.strip():
        return -1
    return len(code)


def filter_header(lines):
    out = list(lines)
    n = len(lines)
    # The file comment.
    i = 0
    if n and re.match(r'\s*// shellspace/\S+\.h\s*$', lines[0]):
        while i < n and lines[i].lstrip().startswith('//'):
            i += 1
        out[0] = '/** @file\n'
        for k in range(1, i):
            text = lines[k].lstrip()[2:].rstrip('\n')
            out[k] = ' *' + text + '\n'
        out[i - 1] = out[i - 1].rstrip('\n') + ' */\n'
    # Declarations: scope stack of 'scope' (namespace/class/enum) or 'body'.
    stack = []
    head = ''  # code since the last ; { }
    block = []  # indices of the pending // comment block
    for k in range(i, n):
        line = lines[k]
        stripped = line.strip()
        in_body = 'body' in stack
        if stripped.startswith('//'):
            block.append(k)
            continue
        if block and stripped and not in_body and not stripped.startswith('}') \
                and not stripped.startswith('#endif') and not stripped.startswith('#include'):
            for b in block:
                out[b] = re.sub(r'^(\s*)//', r'\1///', lines[b], count=1)
        block = []
        if not stripped:
            continue
        at = trailing_comment_at(line)
        if at >= 0 and not in_body and stack and re.search(r'[;,]\s*$', line[:at]):
            out[k] = line[:at] + '///<' + line[at + 2:]
        for c in code_part(line):
            if c == '{':
                stack.append('scope' if SCOPE_HEAD.search(head) and '(' not in head and '=' not in head
                             else 'body')
                head = ''
            elif c == '}':
                if stack:
                    stack.pop()
                head = ''
            elif c == ';':
                head = ''
            else:
                head += c
        if stripped.startswith('#'):
            head = ''
    return out


def check(paths):
    bad = []
    for path in paths:
        with open(path, encoding='utf-8') as f:
            lines = f.readlines()
        name = 'shellspace/' + os.path.basename(path)
        comment = 0
        while comment < len(lines) and lines[comment].lstrip().startswith('//'):
            comment += 1
        if not lines or lines[0].strip() != '// ' + name or comment < 3:
            bad.append(path)
    for path in bad:
        print(f'{path}: no file comment (first line "// shellspace/{os.path.basename(path)}", then what it '
              'computes, units, conventions)', file=sys.stderr)
    return 1 if bad else 0


def main(argv):
    if len(argv) >= 2 and argv[1] == '--check':
        return check(argv[2:])
    if len(argv) != 2:
        print(__doc__, file=sys.stderr)
        return 2
    with open(argv[1], encoding='utf-8') as f:
        sys.stdout.writelines(filter_header(f.readlines()))
    return 0


if __name__ == '__main__':
    sys.exit(main(sys.argv))
