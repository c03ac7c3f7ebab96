# An overlong UTF-8 encoding of '/' (0xC0 0xAF) is not valid UTF-8.
# expect: 1:10: error: invalid UTF-8 byte 0xc0
# exit: 1
printf 'let s = "\300\257"\n'
