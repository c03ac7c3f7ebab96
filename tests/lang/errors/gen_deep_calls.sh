# f(f(f(...))) nested 100,000 deep.
# expect: 2:409: error: expression nested too deeply (limit 200)
# exit: 1
printf 'fn f(x) = x\nlet y = '
head -c 100000 /dev/zero | tr '\0' 'f' | sed 's/f/f(/g'
printf '1'
head -c 100000 /dev/zero | tr '\0' ')'
printf '\n'
