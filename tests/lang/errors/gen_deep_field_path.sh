# A dotted field path a.a.a... with 100,000 components inside a block.
# expect: 2:3: error: field path too long (limit 200)
# exit: 1
printf 'problem p {\n  a'
head -c 100000 /dev/zero | tr '\0' '.' | sed 's/\./.a/g'
printf ' = 1\n}\n'
