#!/bin/bash
# Every public header compiles on its own (included twice) as C11 and as C++17
# with -pedantic -Wall -Wextra -Werror, and declares its functions with C
# linkage under C++: an object file that takes the address of every HF_API
# function of the header must refer to them by their plain C names.
# Usage: check_headers.sh CC CXX SRC_INCLUDE BUILD_INCLUDE   (CXX may be "")
set -euo pipefail
cc=$1 cxx=$2 inc=$3 binc=$4
here=$(cd "$(dirname "$0")" && pwd)
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
headers=("$inc/hydrofiber.h" "$inc"/hydrofiber/*.h "$binc/hydrofiber/version.h")
nh=0 nf=0 fail=0
for h in "${headers[@]}"; do
  rel=${h#"$inc"/}; rel=${rel#"$binc"/}
  base=$(echo "$rel" | tr '/.' '__')
  names=$(sh "$here/hf_api_names.sh" "$h")
  {
    echo "#include <$rel>"
    echo "#include <$rel>"
    if [[ -n "$names" ]]; then
      echo "typedef void (*hf_any_fn)(void);"
      echo "#ifdef __cplusplus"
      echo "#define HF_FN(f) reinterpret_cast<hf_any_fn>(&f)"
      echo "#else"
      echo "#define HF_FN(f) (hf_any_fn)&f"
      echo "#endif"
      echo "extern const hf_any_fn hf_refs_$base[];"
      echo "const hf_any_fn hf_refs_$base[] = {"
      for n in $names; do echo "  HF_FN($n),"; done
      echo "};"
    else
      echo "extern int hf_header_check_$base;"
      echo "int hf_header_check_$base;"
    fi
  } > "$tmp/$base.c"
  cp "$tmp/$base.c" "$tmp/$base.cpp"
  nh=$((nh + 1))
  if ! "$cc" -std=c11 -pedantic -Wall -Wextra -Werror -I"$inc" -I"$binc" -c "$tmp/$base.c" -o "$tmp/$base.c.o"; then
    echo "FAIL: $rel does not compile on its own as C11"; fail=1
  fi
  if [[ -n "$cxx" ]]; then
    if ! "$cxx" -std=c++17 -pedantic -Wall -Wextra -Werror -I"$inc" -I"$binc" -c "$tmp/$base.cpp" -o "$tmp/$base.cpp.o"; then
      echo "FAIL: $rel does not compile on its own as C++17"; fail=1
      continue
    fi
    und=$(nm -u "$tmp/$base.cpp.o" | awk '{print $NF}')
    for n in $names; do
      nf=$((nf + 1))
      if ! grep -qx "$n" <<<"$und"; then
        echo "FAIL: $rel: $n has no C linkage under C++ (missing extern \"C\" guard?)"; fail=1
      fi
    done
  fi
done
[[ -n "$cxx" ]] || echo "note: no C++ compiler given, C++ checks skipped"
(( fail == 0 )) || exit 1
echo "headers: $nh headers compile alone as C11${cxx:+ and C++17}; $nf functions have C linkage under C++"
