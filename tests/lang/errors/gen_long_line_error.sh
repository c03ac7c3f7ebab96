# A 10 MB line with an error at its end: the column is counted right and the quoted line is cut.
# expect: 1:10485772: error: cannot apply '+' to a string and a plain number
# exit: 1
printf 'let s = "'
head -c 10485760 /dev/zero | tr '\0' 'a'
printf '" + 1\n'
