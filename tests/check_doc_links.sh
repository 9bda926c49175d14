#!/bin/sh
# The documentation that ships is self-contained: no file names the project's
# unpublished notes, every *.md named by a header, source, test, example or doc
# exists in the repository, and every "FILE.md §N" / "FILE.md N.N" names a
# section that FILE has. Usage: check_doc_links.sh SOURCE_DIR
set -u
cd "${1:?usage: check_doc_links.sh SOURCE_DIR}" || exit 2
self=tests/check_doc_links.sh
fail=0
files=$(find README.md docs examples include lib python tests -type f \
          \( -name '*.md' -o -name '*.[ch]' -o -name '*.cc' -o -name '*.cpp' -o -name '*.hpp' \
             -o -name '*.f90' -o -name '*.py' -o -name '*.scene' -o -name '*.txt' -o -name '*.cmake' \
             -o -name '*.sh' -o -name '*.awk' \) 2>/dev/null | grep -v "^$self\$" | sort)

# 1. no pointer to files users do not have
pat='\.\./shared|shared/paper|shared/design'
if hits=$(printf '%s\n' $files | xargs grep -nE "$pat" 2>/dev/null) && [ -n "$hits" ]; then
  printf 'names unpublished notes (%s):\n%s\n' "$pat" "$hits"
  fail=1
fi

# 2. every named *.md exists: relative to the repository, to the naming file, in docs/,
#    or (a page a program writes into a folder of its user's, "DIR/name.md") under docs/
resolve() { # name, naming file -> path or nothing
  for c in "$1" "$(dirname "$2")/$1" "docs/$1"; do
    [ -f "$c" ] && { printf '%s\n' "$c"; return 0; }
  done
  c=$(find docs -name "$(basename "$1")" -type f | head -n 1)
  [ -n "$c" ] && { printf '%s\n' "$c"; return 0; }
  return 1
}
for f in $files; do
  for name in $(grep -oE '[A-Za-z0-9_][A-Za-z0-9_./-]*\.md\b' "$f" | sort -u); do
    case "$name" in *://*|www.*|github.com/*) continue ;; esac
    resolve "$name" "$f" >/dev/null || { echo "$f names $name, which is not in the repository"; fail=1; }
  done
  # 3. numbered sections exist
  grep -oE '[A-Za-z0-9_][A-Za-z0-9_./-]*\.md (§ ?[0-9]+|[0-9]+\.[0-9]+)' "$f" | sort -u |
  while read -r name sec; do
    target=$(resolve "$name" "$f") || continue
    num=${sec#§}; num=${num# }
    grep -qE "^#+ $num[. ]" "$target" || { echo "$f names $name $sec, a section $target does not have"; exit 1; }
  done || fail=1
done
[ $fail -eq 0 ] && echo "documentation pointers: all resolve"
exit $fail
