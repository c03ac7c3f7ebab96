# {a = {a = {a = ...}}} nested 100,000 deep.
# expect: 1:509: error: expression nested too deeply (limit 200)
# exit: 1
printf 'let x = '
head -c 100000 /dev/zero | tr '\0' '{' | sed 's/{/{a = /g'
printf '1'
head -c 100000 /dev/zero | tr '\0' '}'
printf '\n'
