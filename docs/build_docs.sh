#!/bin/sh
# Builds shellspace's API reference with Doxygen (docs/Doxyfile) into OUTPUT_DIR
# (default: build/docs of the clone) and fails on any Doxygen warning or on a public
# header without a file comment. Exits 77 (ctest: skipped) if doxygen or python3 is
# missing. Usage: sh docs/build_docs.sh [OUTPUT_DIR]
set -eu
here=$(cd "$(dirname "$0")" && pwd)
out=${1:-$here/../build/docs}
for tool in doxygen python3; do
  if ! command -v "$tool" >/dev/null 2>&1; then
    echo "build_docs: $tool not installed (Debian: apt-get install $tool); skipped"
    exit 77
  fi
done
python3 "$here/doxygen_filter.py" --check "$here"/../include/shellspace/*.h
mkdir -p "$out"
cd "$here"
{ cat Doxyfile; echo "OUTPUT_DIRECTORY = $out"; } | doxygen -
echo "build_docs: $out/html/index.html"
