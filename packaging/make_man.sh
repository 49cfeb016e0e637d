#!/usr/bin/env bash
# Writes the man page OUT (gzip -9n) of PROGRAM from the help text it prints, with help2man:
#   make_man.sh PROGRAM VERSION "one-line description" OUT [--commands]
# --commands: monoscope-cli; each command's own --help becomes a subsection of COMMANDS.
set -euo pipefail
prog=$1 version=$2 name=$3 out=$4 commands=${5:-}
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
inc=$tmp/extra.h2m
{
  if [ "$commands" = --commands ]; then
    echo "[COMMANDS]"
    "$prog" --help | awk '/^  [a-z]/ {print $1}' | while read -r c; do
      echo ".SS $c"
      echo ".nf"
      # Lines starting with . or ' would be read as roff requests: \& before them.
      "$prog" "$c" --help | sed -e 's/\\/\\e/g' -e "s/^\\([.']\\)/\\\\\\&\\1/"
      echo ".fi"
    done
  fi
  echo "[SEE ALSO]"
  echo "The parameter table: /usr/share/doc/monoscope/parameters.md"
  echo "(also printed by \\fBmonoscope-cli params\\fR)."
  echo "[AUTHOR]"
  echo "Monoscope developers."
  echo "[COPYRIGHT]"
  echo "Copyright 2026 Monoscope developers. MIT licence (/usr/share/doc/monoscope/copyright)."
} >"$inc"
help2man --no-info --no-discard-stderr --version-string="$version" --name="$name" \
  --include="$inc" --output="$tmp/page.1" "$prog"
gzip -9n -c "$tmp/page.1" >"$out"
