# 2^2^2^...: '^' is right associative, so this nests 100,000 deep.
# expect: 1:409: error: expression nested too deeply (limit 200)
# exit: 1
printf 'let x = 2'
head -c 100000 /dev/zero | tr '\0' '^' | sed 's/\^/^2/g'
printf '\n'
