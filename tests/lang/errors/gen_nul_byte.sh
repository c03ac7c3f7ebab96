# A NUL byte in the middle of a line.
# expect: 1:10: error: unexpected NUL byte
# exit: 1
printf 'let x = 1\000\nlet y = 2\n'
