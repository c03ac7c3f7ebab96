# 100,000 nested parentheses: an error at the nesting limit, not a stack overflow.
# expect: 1:209: error: expression nested too deeply (limit 200)
# exit: 1
printf 'let x = '
head -c 100000 /dev/zero | tr '\0' '('
printf '1'
head -c 100000 /dev/zero | tr '\0' ')'
printf '\n'
