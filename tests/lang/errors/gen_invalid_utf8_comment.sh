# Invalid UTF-8 is an error even inside a comment (a UTF-16 byte-order mark here).
# expect: 2:3: error: invalid UTF-8 byte 0xff
# exit: 1
printf 'let x = 1\n# \377\376 comment\n'
