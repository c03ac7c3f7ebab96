#!/bin/sh
# layers.sh: the include directions of tests/layers.txt hold for every file of app/, lang/, src/
# and include/hypoload/ (a library never includes an application header, a lower layer never a
# higher one, a private header stays in its module). Usage: layers.sh [ROOT] (default: .).
set -u
root=${1:-.}
cd "$root" || exit 2
table=tests/layers.txt
[ -r "$table" ] || { echo "FAIL: no $table"; exit 1; }

# One line per quoted include: "FILE RESOLVED", resolved as the compiler does (the including
# file's folder first, then -Iinclude -Ilang -Isrc -Iapp); includes of files not in the tree
# (system or generated headers) are skipped.
pairs=$(for f in app/*.[ch] lang/*.[ch] src/*.[ch] include/hypoload/*.h; do
  [ -e "$f" ] || continue
  d=${f%/*}
  sed -n 's/^[[:space:]]*#[[:space:]]*include[[:space:]]*"\([^"]*\)".*/\1/p' "$f" | while read -r inc; do
    for r in "$d/$inc" "include/$inc" "lang/$inc" "src/$inc" "app/$inc"; do
      if [ -f "$r" ]; then echo "$f $r"; break; fi
    done
  done
done)

printf '%s\n' "$pairs" | awk -v table="$table" '
  BEGIN {
    while ((getline line < table) > 0) {
      sub(/#.*/, "", line)
      n = split(line, w, /[ \t]+/)
      if (n == 0 || w[1] == "") { if (n > 1) { for (i = 2; i <= n; i++) w[i - 1] = w[i]; n-- } else continue }
      if (w[1] == "allow") { allowed[w[2] " " w[4]] = 1; continue }
      for (i = 3; i <= n; i++) {
        if (w[i] ~ /\/$/) dir_layer[w[i]] = w[2]; else mod_layer[w[i]] = w[2]
      }
      rank[w[2]] = w[1] + 0
    }
  }
  function base(f) { sub(/.*\//, "", f); return f }
  function module(f,   b) { b = base(f); sub(/\..*/, "", b); sub(/_.*/, "", b); return b }
  function folder(f) { sub(/[^\/]*$/, "", f); return f }
  function layer(f,   d, m) {
    d = folder(f)
    if (d in dir_layer) return dir_layer[d]
    m = module(f)
    if (m in mod_layer) return mod_layer[m]
    return ""
  }
  NF == 2 {
    a = $1; b = $2
    la = layer(a); lb = layer(b)
    if (la == "") { if (!(a in unknown)) { unknown[a] = 1; print "FAIL: " a ": module " module(a) " has no layer in " table; bad++ } next }
    if (lb == "") { if (!(b in unknown)) { unknown[b] = 1; print "FAIL: " b ": module " module(b) " has no layer in " table; bad++ } next }
    checked++
    why = ""
    if (la != lb && rank[lb] >= rank[la])
      why = (rank[lb] > rank[la] ? "the lower layer " la " includes the higher layer " lb : "the layers " la " and " lb " are peers")
    else if (folder(b) != "include/hypoload/") {
      if (folder(b) != folder(a)) why = "a private header of " folder(b) " outside its folder"
      else if (folder(b) == "src/" && module(a) != module(b)) why = "module " module(a) " includes a private header of module " module(b)
    }
    if (why == "") next
    if ((a " " b) in allowed) { used[a " " b] = 1; print "allowed: " a " -> " b " (" why ")"; next }
    print "FAIL: " a " includes " b ": " why
    bad++
  }
  END {
    for (k in allowed) if (!(k in used)) { split(k, p, " "); print "FAIL: allow " p[1] " -> " p[2] " in " table " is no longer needed: remove it"; bad++ }
    printf "%d includes checked, %d violations\n", checked, bad
    exit bad > 0
  }'
