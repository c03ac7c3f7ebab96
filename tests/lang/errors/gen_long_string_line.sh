# A 10 MB line: one string literal of 10,485,760 characters. Valid.
# exit: 0
printf 'let s = "'
head -c 10485760 /dev/zero | tr '\0' 'a'
printf '"\nlet n = len(s)\n'
