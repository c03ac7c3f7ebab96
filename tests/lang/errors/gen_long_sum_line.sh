# A 1 MB line holding one expression 1 + 1 + ... + 1 (262,144 terms): a left-deep syntax tree
# that must be evaluated without recursing once per term (no stack overflow). Valid.
# (10 MB lines: gen_long_string_line.sh and gen_long_line_error.sh.)
# exit: 0
printf 'let x = 1'
head -c 262144 /dev/zero | tr '\0' '+' | sed 's/+/ + 1/g'
printf '\n'
