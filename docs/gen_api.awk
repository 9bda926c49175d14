# Generates docs/api.md from the public headers: every documented declaration
# with its comment, in header order. Run: awk -f docs/gen_api.awk include/hydrofiber/*.h
function flush_decl() {
  if (decl != "") {
    gsub(/HF_API /, "", decl)
    print "```c"
    print decl
    print "```"
    print ""
    print doc
    print ""
  }
  decl = ""; doc = ""
}
BEGIN { print "# libhydrofiber API reference"; print ""; print "Generated from the public headers by `docs/gen_api.awk` (ctest `api_doc` checks that it is current). Do not edit."; print "" }
FNR == 1 { flush_decl(); f = FILENAME; sub(/.*include\//, "", f); print "## " f; print ""; state = 0 }
# file-level comment (@file): printed as the section's introduction
/^\/\*\*/ { incomment = 1; text = ""; }
incomment {
  line = $0
  sub(/^ *\/?\*+\/? ?/, "", line)
  sub(/ *\*\/ *$/, "", line)
  if (line !~ /^@file/) text = text (text == "" ? "" : "\n") line
  if ($0 ~ /\*\//) {
    incomment = 0
    if ($0 ~ /^\/\*\*<|\*\/.*[;,]/) { next }
    if (text ~ /^@brief/ || 1) { pending = text }
    if (FNR < 25 && !seen_first[FILENAME]) { seen_first[FILENAME] = 1; sub(/^@brief /, "", pending); print pending; print ""; pending = ""; }
  }
  next
}
pending != "" && /^[A-Za-z]/ {
  d = $0
  if (d ~ /^typedef (enum|struct)/ && d !~ /;/) { # a definition, not "typedef struct x x;"
    while (d !~ /\} *[A-Za-z_]+;/ && (getline nl) > 0) d = d "\n" nl
  } else {
    while (d !~ /[;{]/ && (getline nl) > 0) d = d "\n" nl
    sub(/ *\{.*/, "", d)
  }
  doc = pending
  gsub(/@brief /, "", doc)
  gsub(/@param\[(in|out)\] */, "- `", doc)
  gsub(/@param */, "- `", doc)
  gsub(/@return/, "Returns:", doc)
  # close the backtick after the parameter name
  n = split(doc, L, "\n"); doc = ""
  for (i = 1; i <= n; i++) { l = L[i]; if (l ~ /^- `/) { sub(/^- `[^ ]+/, "&`", l) } doc = doc (i > 1 ? "\n" : "") l }
  decl = d
  flush_decl()
  pending = ""
  next
}
# an exported declaration without a doc comment is an error
/^HF_API/ { undocumented = undocumented "\n  " FILENAME ": " $0 }
END {
  flush_decl()
  if (undocumented != "") { print "undocumented public functions:" undocumented > "/dev/stderr"; exit 1 }
}
