#!/usr/bin/env python3
"""Checks the rules of difflock::ecu, the run-time core (top-level CMakeLists.txt).

  check_ecu_core.py includes --cxx CXX --src SRC_DIR --allowed H... --sources S... -- FLAGS...
      Compiles the core sources (as one unity TU) with -fsyntax-only -fno-exceptions -H: a
      `throw` anywhere the core parses or instantiates is a compile error, and the header
      trace must not
      reach toml++, CLI11, LAPACK/BLAS or <iostream>/<fstream>. Every project file in the
      trace must be a core header (--allowed), and the core's own #include lines may name
      only standard headers other than iostreams, Eigen and core headers.
  check_ecu_core.py symbols --nm NM --archive LIB [--link-libraries LIST]
      The target links no LAPACK/BLAS, toml++, CLI11 or other difflock module, and the
      archive's undefined symbols: no exception throwing (__cxa_throw and friends), no
      allocation (operator new / malloc), no toml::, CLI::, LAPACK (Fortran `d...._`
      names) or iostreams, and no difflock:: symbol from outside the core.

Prints one line per violation and exits 1 when there is any; exit 0 means the rules hold.
"""
import argparse
import os
import re
import subprocess
import sys
import tempfile

# Anywhere in the header trace (through Eigen or the standard library as well).
FORBIDDEN_ANYWHERE = [
    (re.compile(r"toml\+\+|/toml\.h(pp)?$"), "toml++"),
    (re.compile(r"/CLI/|CLI11"), "CLI11"),
    (re.compile(r"lapack|cblas|/f77blas|/openblas", re.I), "LAPACK/BLAS"),
    (re.compile(r"/iostream$"), "<iostream>"),
    (re.compile(r"/fstream$"), "<fstream>"),
]
# Standard headers the core must not include itself (Eigen/Core pulls <sstream> in for its
# own IO helpers, which the core never calls: the symbol check proves that).
FORBIDDEN_DIRECT = {"iostream", "fstream", "sstream", "istream", "ostream", "strstream",
                    "syncstream", "spanstream", "filesystem", "thread"}
INCLUDE_LINE = re.compile(r'^\s*#\s*include\s*([<"])([^>"]+)[>"]')


def check_includes(args, extra):
    src = os.path.realpath(args.src)
    allowed = {os.path.realpath(h) for h in args.allowed}
    problems = []
    project_files = set()
    sources = [os.path.realpath(x) for x in args.sources]
    allowed |= set(sources)
    project_files.update(sources)
    # One translation unit of all core sources, as the unity build compiles difflock::ecu:
    # every header any of them reaches appears in the trace at its first inclusion.
    with tempfile.TemporaryDirectory() as tmp:
        unity = os.path.join(tmp, "ecu_core.cpp")
        with open(unity, "w", encoding="utf-8") as f:
            f.writelines(f'#include "{x}"\n' for x in sources)
        cmd = [args.cxx, "-std=c++20", "-fsyntax-only", "-fno-exceptions", "-H", "-I", src,
               *extra, unity]
        run = subprocess.run(cmd, capture_output=True, text=True)
    trace = [m.group(1) for m in (re.match(r"^\.+ (.+)$", l) for l in run.stderr.splitlines())
             if m]
    if run.returncode != 0:
        text = run.stderr.split("Multiple include guards may be useful for:")[0]
        errors = [l for l in text.splitlines() if not re.match(r"^\.+ ", l)]
        problems.append("the core does not compile with -fno-exceptions:\n" + "\n".join(errors))
    for name in trace:
        header = os.path.realpath(name)
        for pattern, what in FORBIDDEN_ANYWHERE:
            if pattern.search(header):
                problems.append(f"the core reaches {what} ({header})")
        if header.startswith(src + os.sep):
            project_files.add(header)
            if header not in allowed:
                problems.append(f"the core includes {header}, not a core header")
    for path in sorted(project_files):
        with open(path, encoding="utf-8") as f:
            for number, text in enumerate(f, 1):
                m = INCLUDE_LINE.match(text)
                if not m:
                    continue
                kind, name = m.groups()
                if kind == "<" and name in FORBIDDEN_DIRECT:
                    problems.append(f"{path}:{number}: includes <{name}>")
                if kind == "<" and "/" in name and not name.startswith(("Eigen/", "unsupported/Eigen/")):
                    problems.append(f"{path}:{number}: includes <{name}>, not a standard or Eigen header")
                if kind == '"' and os.path.realpath(os.path.join(src, name)) not in allowed:
                    problems.append(f"{path}:{number}: includes \"{name}\", not a core header")
    return problems, len(args.sources), len(project_files)


FORBIDDEN_SYMBOLS = [
    (re.compile(r"__cxa_(allocate_exception|throw|rethrow)\b"), "throws an exception"),
    (re.compile(r"\bstd::__throw_"), "throws an exception (libstdc++ helper)"),
    (re.compile(r"\boperator new\b|^malloc$|^calloc$|^realloc$|^posix_memalign$|^aligned_alloc$"),
     "allocates"),
    (re.compile(r"\btoml::"), "uses toml++"),
    (re.compile(r"\bCLI::"), "uses CLI11"),
    (re.compile(r"^[sdcz][a-z0-9]{2,6}_$"), "calls LAPACK/BLAS"),
    (re.compile(r"std::(basic_[io]?f?stream|basic_ostream|basic_istream|ios_base|cout|cerr|clog)\b"),
     "uses iostreams"),
    (re.compile(r"\bdifflock::"), "needs a difflock symbol outside the core"),
]


def check_symbols(args):
    run = subprocess.run([args.nm, "-C", "--undefined-only", args.archive],
                         capture_output=True, text=True)
    if run.returncode != 0:
        return [f"{args.nm} failed on {args.archive}: {run.stderr.strip()}"], 0
    problems = []
    names = set()
    for line in run.stdout.splitlines():
        m = re.match(r"^\s+U (.+)$", line)
        if not m:
            continue
        names.add(m.group(1))
    for lib in filter(None, args.link_libraries.split(";")):
        if re.search(r"lapack|blas|toml|CLI11|difflock(_|::)(?!ecu\b)", lib, re.I):
            problems.append(f"{os.path.basename(args.archive)} links {lib}")
    for name in sorted(names):
        for pattern, what in FORBIDDEN_SYMBOLS:
            if pattern.search(name):
                problems.append(f"{os.path.basename(args.archive)}: {what}: {name}")
    return problems, len(names)


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    sub = parser.add_subparsers(dest="what", required=True)
    inc = sub.add_parser("includes")
    inc.add_argument("--cxx", required=True)
    inc.add_argument("--src", required=True)
    inc.add_argument("--allowed", nargs="+", required=True)
    inc.add_argument("--sources", nargs="+", required=True)
    sym = sub.add_parser("symbols")
    sym.add_argument("--nm", required=True)
    sym.add_argument("--archive", required=True)
    sym.add_argument("--link-libraries", default="",
                     help="the target's LINK_LIBRARIES (a CMake list), checked as well")
    argv = sys.argv[1:]
    extra = []
    if "--" in argv:
        extra = argv[argv.index("--") + 1:]
        argv = argv[:argv.index("--")]
    args = parser.parse_args(argv)
    if args.what == "includes":
        problems, n_sources, n_files = check_includes(args, extra)
        summary = f"{n_sources} core sources, {n_files} project files checked"
    else:
        problems, n_names = check_symbols(args)
        summary = f"{n_names} undefined symbols checked"
    for p in problems:
        print(p)
    print(f"ecu core rules: {summary}, {len(problems)} violation(s)")
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
