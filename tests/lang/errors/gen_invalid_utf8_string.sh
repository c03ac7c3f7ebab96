# A Latin-1 byte inside a string (the file is not UTF-8).
# expect: 1:13: error: invalid UTF-8 byte 0xe9
# exit: 1
printf 'let s = "caf\351"\n'
