# A file that does not end in a newline is fine.
# exit: 0
printf 'let x = 1 m'
