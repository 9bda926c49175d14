# Generates the bind(C) part of the Fortran module `hydrofiber` from the C
# public headers, so that the module cannot drift from them.
#
#   awk -v what=interfaces -f gen_interfaces.awk include/hydrofiber/*.h build/include/hydrofiber/version.h
#   awk -v what=constants  -f gen_interfaces.awk (same files)
#   awk -v what=names      -f gen_interfaces.awk (same files)    # one C function name a line
#
# interfaces: one interface body per HF_API function (to be included inside an
#             `interface ... end interface` block of a module that uses iso_c_binding);
# constants:  integer(c_int) parameters for every enumerator of the headers'
#             enums (HF_OK, HF_EINVAL, ..., HF_STOP_*) and for every #define of
#             an integer literal (HF_MULTIPOLE_MAX_ORDER, HF_VERSION_MAJOR, ...),
#             and character parameters for #defines of string literals.
#
# Mapping (C -> Fortran dummy):
#   hf_x **out (name "out")          type(c_ptr), intent(out)
#   hf_x **h   (destroy)             type(c_ptr), intent(inout)
#   [const] hf_x *h, void *p          type(c_ptr), value
#   const volatile sig_atomic_t *f    type(c_ptr), value
#   *_fn callbacks                    type(c_funptr), value
#   double / int / size_t             real(c_double) / integer(c_int) / integer(c_size_t), value
#   const double *x (x, f: 3M)        real(c_double), intent(in) :: x(3,*)
#   double *u (u, f, f_accum, x: 3M)  real(c_double), intent(out) :: u(3,*)
#   double[3] (centre, force, v)      (3);  double[4] (r): (4);  other arrays (mat): (*)
#   double *theta, int *stop, ...     scalar, intent(out) (t: intent(inout))
#   (the shape of a double array is read from the doc comment's "@param NAME
#   ... `double[3M]`" (3,*), `double[3]` (3), `double[9 n^2]` (*); the rules by
#   name above apply to parameters whose comment gives no shape)
#   const char *s                     character(kind=c_char), intent(in) :: s(*)  (end it with c_null_char)
#   char *buf                         character(kind=c_char), intent(out) :: buf(*)
#   const char **msg                  type(c_ptr), intent(out)   (see hf_c_string)
#   returned pointers                 type(c_ptr)
# A type the generator does not know stops it with an error (exit status 1).

function trim(s) { sub(/^[ \t\n]+/, "", s); sub(/[ \t\n]+$/, "", s); return s }

function fail(msg) { print "gen_interfaces.awk: " msg > "/dev/stderr"; failed = 1 }

# Fortran declaration of one C parameter "type name" of function fn.
function fparam(p, fn,    name, type, n, isconst, base, stars) {
  p = trim(p)
  gsub(/[ \t]+/, " ", p)
  # split into type and name: the name is the trailing identifier
  if (!match(p, /[A-Za-z_][A-Za-z0-9_]*$/)) { fail(fn ": cannot parse parameter '" p "'"); return "" }
  name = substr(p, RSTART)
  type = trim(substr(p, 1, RSTART - 1))
  if (type == "" ) { fail(fn ": parameter without a name: '" p "'"); return "" }
  stars = type; gsub(/[^*]/, "", stars)
  base = type; gsub(/\*/, "", base); base = trim(base)
  isconst = (base ~ /^const /)
  sub(/^const /, "", base); base = trim(base)
  pname = name
  if (base ~ /_fn$/ && stars == "") return "type(c_funptr), value :: " name
  if (stars == "**") {
    if (base == "char") return "type(c_ptr), intent(out) :: " name
    if (base ~ /^hf_[a-z_]+$/) return "type(c_ptr), intent(" (name == "out" ? "out" : "inout") ") :: " name
    fail(fn ": unsupported type '" type "' of '" name "'"); return ""
  }
  if (stars == "*") {
    if (base == "void") return "type(c_ptr), value :: " name
    if (base == "volatile sig_atomic_t") return "type(c_ptr), value :: " name
    if (base ~ /^hf_[a-z_]+$/) return "type(c_ptr), value :: " name
    if (base == "char") return "character(kind=c_char), intent(" (isconst ? "in" : "out") ") :: " name "(*)"
    if (base == "double" && (name in docshape))
      return "real(c_double), intent(" (isconst ? "in" : "out") ") :: " name "(" docshape[name] ")"
    if (base == "double") {
      if (name == "x" || name == "f" || name == "u" || name == "f_accum") return "real(c_double), intent(" (isconst ? "in" : "out") ") :: " name "(3,*)"
      if (name == "centre" || name == "force" || name == "v") return "real(c_double), intent(" (isconst ? "in" : "out") ") :: " name "(3)"
      if (name == "r") return "real(c_double), intent(" (isconst ? "in" : "out") ") :: " name "(4)"
      if (isconst || name == "mat") return "real(c_double), intent(" (isconst ? "in" : "out") ") :: " name "(*)"
      if (name == "t") return "real(c_double), intent(inout) :: " name
      return "real(c_double), intent(out) :: " name
    }
    if (base == "int")    return (isconst ? "integer(c_int), intent(in) :: " name "(*)" : "integer(c_int), intent(out) :: " name)
    if (base == "size_t") return (isconst ? "integer(c_size_t), intent(in) :: " name "(*)" : "integer(c_size_t), intent(out) :: " name)
    fail(fn ": unsupported type '" type "' of '" name "'"); return ""
  }
  if (stars == "") {
    if (base == "double") return "real(c_double), value :: " name
    if (base == "int")    return "integer(c_int), value :: " name
    if (base == "size_t") return "integer(c_size_t), value :: " name
    if (base == "unsigned" || base == "unsigned int") return "integer(c_int), value :: " name
    if (base ~ /^(hf_status|hf_stop_reason)$/ || (base in enum_types)) return "integer(c_int), value :: " name
    if (base == "bool" || base == "_Bool") return "logical(c_bool), value :: " name
    if (base == "float") return "real(c_float), value :: " name
    if (base == "long") return "integer(c_long), value :: " name
    if (base == "int64_t" || base == "uint64_t") return "integer(c_int64_t), value :: " name
    if (base == "int32_t" || base == "uint32_t") return "integer(c_int32_t), value :: " name
  }
  fail(fn ": unsupported type '" type "' of '" name "'")
  return ""
}

# "@param NAME  ... `double[3M]`": remember NAME's shape (3,* / 3 / 4 / *)
function doc_line(l,    nm, dim) {
  if (l !~ /@param/ || l !~ /`(const )?double\[[^]]*\]`/) return
  sub(/.*@param(\[[a-z]+\])?[ \t]+/, "", l)
  if (!match(l, /^[A-Za-z_][A-Za-z0-9_]*/)) return
  nm = substr(l, 1, RLENGTH)
  match(l, /double\[[^]]*\]/)
  dim = substr(l, RSTART + 7, RLENGTH - 8)
  gsub(/[ \t]/, "", dim)
  if (dim ~ /^3(\*?[A-Za-z_]+)$/) docshape[nm] = "3,*"
  else if (dim ~ /^[0-9]+$/) docshape[nm] = dim
  else docshape[nm] = "*"
}

function fresult(rtype, fn) {
  rtype = trim(rtype)
  gsub(/[ \t]+/, " ", rtype)
  if (rtype ~ /\*$/) return "type(c_ptr)"
  sub(/^const /, "", rtype)
  if (rtype == "int" || rtype == "hf_status" || (rtype in enum_types)) return "integer(c_int)"
  if (rtype == "bool" || rtype == "_Bool") return "logical(c_bool)"
  if (rtype == "size_t") return "integer(c_size_t)"
  if (rtype == "unsigned" || rtype == "unsigned int") return "integer(c_int)"
  if (rtype == "uint64_t" || rtype == "int64_t") return "integer(c_int64_t)"
  if (rtype == "double") return "real(c_double)"
  if (rtype == "void") return ""
  fail(fn ": unsupported return type '" rtype "'")
  return ""
}

function emit_decl(d,    open, cpos, head, args, fn, rtype, n, P, i, names, decls, kind, line) {
  gsub(/\n/, " ", d)
  sub(/^HF_API[ \t]+/, "", d)
  open = index(d, "(")
  cpos = length(d); while (cpos > 0 && substr(d, cpos, 1) != ")") cpos--
  head = trim(substr(d, 1, open - 1))
  args = trim(substr(d, open + 1, cpos - open - 1))
  match(head, /[A-Za-z_][A-Za-z0-9_]*$/)
  fn = substr(head, RSTART)
  rtype = trim(substr(head, 1, RSTART - 1))
  if (fn in seen) return
  seen[fn] = 1
  nfun++
  funcs[nfun] = fn
  if (what != "interfaces") return
  names = ""; decls = ""
  if (args != "void" && args != "") {
    n = split(args, P, ",")
    for (i = 1; i <= n; i++) {
      line = fparam(P[i], fn)
      names = names (i > 1 ? ", " : "") pname
      decls = decls "      " line "\n"
    }
  }
  kind = fresult(rtype, fn)
  if (kind == "") {
    print "    subroutine " fn "(" names ") &"
    print "        bind(C, name='" fn "')"
    print "      import"
    printf "%s", decls
    print "    end subroutine " fn
  } else {
    print "    function " fn "(" names ") &"
    print "        bind(C, name='" fn "') result(hf_res)"
    print "      import"
    printf "%s", decls
    print "      " kind " :: hf_res"
    print "    end function " fn
  }
  print ""
}

BEGIN {
  if (what == "") what = "interfaces"
  if (what != "names") print "! Generated from the C headers by lib/fortran/gen_interfaces.awk: do not edit."
}
FNR == 1 { hdr = FILENAME; sub(/.*include\//, "", hdr); if (what == "interfaces") print "! --- " hdr }
# comments: a doc comment's "@param NAME ... `double[3M]`" lines give array shapes
/^[ \t]*\/\*/ { for (k in docshape) delete docshape[k]; incomment = ($0 !~ /\*\//); doc_line($0); next }
incomment { doc_line($0); if ($0 ~ /\*\//) incomment = 0; next }
# enums: collect enumerators (NAME = integer)
/^typedef enum/ { inenum = 1 }
inenum {
  line = $0
  sub(/\/\*.*/, "", line)
  if (match(line, /HF_[A-Z0-9_]+[ \t]*=[ \t]*-?[0-9]+/)) {
    e = substr(line, RSTART, RLENGTH)
    split(e, EV, "=")
    cname = trim(EV[1]); cval = trim(EV[2])
    if (!(cname in cseen)) { cseen[cname] = 1; ncon++; cons[ncon] = "integer(c_int), parameter :: " cname " = " cval }
  }
  if (line ~ /\}/) {
    inenum = 0
    if (match(line, /\}[ \t]*[A-Za-z_][A-Za-z0-9_]*/)) { t = substr(line, RSTART + 1, RLENGTH - 1); gsub(/[ \t]/, "", t); enum_types[t] = 1 }
  }
  next
}
/^#define[ \t]+HF_[A-Z0-9_]+[ \t]+-?[0-9]+[ \t]*$/ {
  if (!($2 in cseen)) { cseen[$2] = 1; ncon++; cons[ncon] = "integer(c_int), parameter :: " $2 " = " $3 }
  next
}
/^#define[ \t]+HF_[A-Z0-9_]+[ \t]+"[^"]*"[ \t]*$/ {
  v = $3
  if (!($2 in cseen)) { cseen[$2] = 1; ncon++; cons[ncon] = "character(len=*), parameter :: " $2 " = " v }
  next
}
/^HF_API/ { indecl = 1; decl = "" }
indecl {
  line = $0; gsub(/\/\*[^*]*\*\//, "", line); decl = decl " " line
  if ($0 ~ /;/) { indecl = 0; sub(/;.*/, "", decl); emit_decl(trim(decl)) }
  next
}
END {
  # a constant whose name clashes (Fortran ignores case) with a function, such as
  # HF_VERSION_STRING and hf_version_string(), gets the suffix _H (for "header").
  if (what == "constants") for (i = 1; i <= ncon; i++) {
    c = cons[i]; split(c, W, " :: "); split(W[2], W2, " = ")
    if (tolower(W2[1]) in seen) sub(W2[1] " = ", W2[1] "_H = ", c)
    print "  " c
  }
  if (what == "names") for (i = 1; i <= nfun; i++) print funcs[i]
  if (nfun == 0) fail("no HF_API functions found")
  if (failed) exit 1
}
