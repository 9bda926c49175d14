#!/bin/bash
# The shared library exports only hf_ symbols, and the library has no mutable
# global or static data (no objects in .data or .bss; .data.rel.ro is const).
set -euo pipefail
so=$1 archive=$2
bad=$(nm -D --defined-only "$so" | awk '{print $3}' | grep -v -E '^(hf_|_init$|_fini$|_edata$|_end$|__bss_start$)' || true)
if [[ -n "$bad" ]]; then echo "exported symbols without the hf_ prefix:"; echo "$bad"; exit 1; fi
n=$(nm -D --defined-only "$so" | grep -c ' T hf_' || true)
(( n > 0 )) || { echo "no hf_ functions exported?"; exit 1; }
mut=$(objdump -t "$archive" | awk '/ O / && ($4 ~ /^\.(data|bss)($|\.)/) && ($4 !~ /^\.data\.rel\.ro/) {print}' || true)
if [[ -n "$mut" ]]; then echo "mutable global/static data in the library:"; echo "$mut"; exit 1; fi
echo "symbols: $n hf_ functions exported, no others; no mutable global data"
