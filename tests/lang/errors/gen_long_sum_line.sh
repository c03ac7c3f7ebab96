# A 10 MB line holding one expression 1 + 1 + ... + 1 (2.6 million terms): a left-deep tree that
# must not overflow the stack when it is evaluated.
# exit: 0
printf 'let x = 1'
head -c 2621440 /dev/zero | tr '\0' '+' | sed 's/+/ + 1/g'
printf '\n'
